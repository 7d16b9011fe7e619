function y = poise_simulate(model, u, varargin)
% POISE_SIMULATE  Simulates a model with poise's discretization and simulation.
%
%   y = poise_simulate(model, u, 'ts', Ts)    % a continuous model, ZOH at Ts
%   y = poise_simulate(model, u, 'x0', x0)    % a discrete model (Ts > 0)
%
%   x(k+1) = Ad x(k) + Bd u(k), y(k) = C x(k) + D u(k) for k = 1 .. N, with (Ad, Bd) the
%   zero-order-hold discretization of a continuous model at 'ts' (poise's c2d), as lsim of
%   the control package does for c2d(sys, Ts, 'zoh').
%
%   model  a struct with A, B, C, D and Ts (poise_fit's second output, an observer struct),
%          or an ss
%   u      N x m inputs; 'x0' the initial state (default zero)
%   y      N x p outputs
%
%   Example:
%     [p2, fit2] = poise_fit(frf, 'modes', 1);
%     y = poise_simulate(fit2, [rec.u rec.d], 'ts', 1/rec.fs);
%
%   See also: poise_fit.
  if isobject(model)
    model = poise_from_ss(model, false);
  end
  y = poise_gateway('simulate', model, u, varargin{:});
end
