function m = poise_from_ss(sys, need_groups)
% An ss as a model struct: A, B, C, D, Ts and, from InputName/OutputName and
% InputGroup/OutputGroup, the channel names and groups (u, d; y, z) poise_design needs.
  if nargin < 2
    need_groups = true;
  end
  [a, b, c, d] = ssdata(sys);
  m = struct('A', a, 'B', b, 'C', c, 'D', d, 'Ts', max(sys.Ts, 0));
  if ~need_groups
    return;
  end
  m.input_names = sys.InputName(:);
  m.output_names = sys.OutputName(:);
  m.input_groups = groups(sys.InputGroup, size(b, 2), 'InputGroup');
  m.output_groups = groups(sys.OutputGroup, size(c, 1), 'OutputGroup');
end

function out = groups(g, n, what)
  out = repmat({''}, n, 1);
  if isstruct(g)
    names = fieldnames(g);
    for k = 1:numel(names)
      out(g.(names{k})) = names(k);
    end
  end
  if any(cellfun(@isempty, out))
    error('poise:InvalidArgument', ...
          'poise: model: %s: expected every channel in a group (u, d or y, z), as poise_fit returns', what);
  end
end
