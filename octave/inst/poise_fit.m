function [sys, fit] = poise_fit(frf, varargin)
% POISE_FIT  P1 (rigid body + compliance) or P2 (+ resonant modes) from an FRF (poise fit).
%
%   [sys, fit] = poise_fit(frf, 'modes', k)
%   [sys, fit] = poise_fit(frf, 'modes', 'auto', 'max_modes', K)
%
%   Fits P1 = M_inv/s^2 + D ('modes', 0) or P2 = P1 + k resonant modes ('modes', k) to the FRF
%   by weighted least squares and variable projection, with the rigid-body rank chosen from
%   the data unless 'rank' is given; 'modes', 'auto' chooses the number of modes from a
%   stabilization diagram. The same computation as `poise fit --frf frf.mat --modes k`.
%
%   frf is the struct of poise_frf (or load('frf.mat') of `poise frf --out frf.mat`).
%
%   Options:
%     'modes'             k >= 0 (default 0: P1), or 'auto'
%     'max_modes'         with 'auto': the most modes kept (default 0: no limit)
%     'rank'              rank of M_inv (default: chosen from the data)
%     'fmin', 'fmax'      band of the lines used (Hz; default: all)
%     'inverse_variance'  true: weight by 1/(element-averaged FRF variance)
%     'continuous'        true: fit the continuous model directly (default: its ZOH
%                         equivalent at the FRF's fs)
%     'max_iterations'    Levenberg-Marquardt iterations (default 100)
%     'reweight_passes'   model-error reweighting passes (default 10)
%     'emphasis'          exponent a of the low-frequency emphasis (f_1/f)^a (default:
%                         2 for inputs held by a controller, 0 for measured forces)
%
%   sys is the continuous model, inputs [u; d] and outputs [y; z]: an ss object with
%   InputName, OutputName and the groups in InputGroup / OutputGroup where the control
%   package is loaded, otherwise the struct fit without its report fields.
%   fit is a struct: A, B, C, D, Ts, input_names, input_groups, output_names,
%   output_groups, sensor_noise_m (the layout of `poise fit --out p.mat`, which poise_design
%   takes), modes (struct array: freq_hz, damping, b, c), rigid_rank, report (status,
%   message, cost, rigid_rank_decision, fraction_within_bound, rms_relative_error,
%   residual_peaks_hz, ...), and with 'auto' order (the stabilization table and decision).
%
%   Errors: poise:InvalidArgument for a bad FRF struct or option; poise:ComputationError when
%   the fit fails.
%
%   Example:
%     [p2, fit2] = poise_fit(frf, 'modes', 1);
%     fit2.modes(1).freq_hz          % the first resonance (Hz)
%     bode(p2(1, 1));                % with the control package
%
%   See also: poise_frf, poise_design, poise_simulate.
  [model, fit] = poise_gateway('fit', frf, varargin{:});
  sys = poise_to_ss(model);
end
