function tf = poise_has_control()
% True when ss and frd are available (Octave's control package loaded, or MATLAB's Control
% System Toolbox).
  tf = exist('ss') > 0 && exist('frd') > 0;
end
