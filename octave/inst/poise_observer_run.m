function [z_hat, d_hat, x_hat] = poise_observer_run(observer, u, y, varargin)
% POISE_OBSERVER_RUN  Runs a designed observer over a record, sample by sample.
%
%   [z_hat, d_hat, x_hat] = poise_observer_run(observer, u, y)
%   [...] = poise_observer_run(observer, u, y, 'realization', 'dense')
%
%   Steps poise's real-time runtime (the one the exported C header's observer_step mirrors)
%   over the record: at sample k it takes the held input u(k-1) (zero at k = 1) and the
%   sensors y(k), and gives
%
%       x_hat(k) = Phi x_hat(k-1) + Gamma u(k-1) + M y(k)
%       z_hat(k) = Cz x_hat(k) + Dzu u(k-1),     d_hat(k) = Cd x_hat(k)
%
%   observer  the struct of poise_design (or load('observer.mat') of poise design)
%   u         N x nu applied actuator inputs, u(k) applied over [t_k, t_k+1)
%   y         N x ny sensor outputs
%   'realization'  'auto' (default: the modal form when well conditioned), 'modal' or
%                  'dense'; the results agree to rounding
%
%   z_hat (N x nz), d_hat (N x nd) and x_hat (N x n, the state in the design's coordinates)
%   per sample.
%
%   Errors: poise:InvalidArgument for a bad observer struct, sizes that do not match it, or
%   a non-finite sample.
%
%   Example:
%     rec = load('exp/experiment_5_d1.mat');
%     [z_hat, d_hat] = poise_observer_run(obs, rec.u, rec.y);
%     plot(rec.z - z_hat);
%
%   See also: poise_design.
  [z_hat, d_hat, x_hat] = poise_gateway('observer_run', observer, u, y, varargin{:});
end
