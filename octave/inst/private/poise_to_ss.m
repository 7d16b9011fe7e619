function sys = poise_to_ss(m)
% A model struct (A, B, C, D, Ts, names, groups) as an ss with its names and groups, where the
% control package is loaded; otherwise the struct itself.
  if ~poise_has_control()
    sys = m;
    return;
  end
  sys = ss(m.A, m.B, m.C, m.D, m.Ts);
  sys.InputName = m.input_names;
  sys.OutputName = m.output_names;
  sys.InputGroup = groups(m.input_groups);
  sys.OutputGroup = groups(m.output_groups);
end

function g = groups(names)
  g = struct();
  for k = 1:numel(names)
    if isfield(g, names{k})
      g.(names{k})(end + 1) = k;
    else
      g.(names{k}) = k;
    end
  end
end
