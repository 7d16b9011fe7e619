function observer = poise_design(model, varargin)
% POISE_DESIGN  The augmented Kalman disturbance observer for a fitted model (poise design).
%
%   observer = poise_design(model, 'fs', fs)
%   observer = poise_design(model, 'fs', fs, 'r', r, 'noise', sigma, 'q', q, 'q_s', q_s, ...
%                           'disturbance', 'integrator')
%
%   Designs the augmented Kalman disturbance observer (docs/method.md section 4) for the model
%   and returns its discrete current estimator at the sample rate fs, as
%   `poise design --model p.mat --fs FS` does (the stage sweep --sweep is the CLI's only).
%
%   model is the second output of poise_fit (or load('p2.mat') of `poise fit --out p2.mat`),
%   or an ss whose InputGroup / OutputGroup hold u, d and y, z (as poise_fit returns).
%
%   Options:
%     'fs'           sample rate of the observer (Hz), required
%     'r'            sensor noise intensity r (m^2 s); default sigma^2/fs
%     'noise'        sensor noise sigma per sample (m): 'auto' (default: the model's
%                    sensor_noise_m; 1e-9 without one), one value, or one per sensor; shapes
%                    R = r diag(sigma^2)/mean(sigma^2)
%     'q'            intensity of the disturbance's white noise (default 1, N^2/s)
%     'q_s'          actuator force noise intensity (default 1e-8, N^2 s)
%     'disturbance'  'integrator' (default), 'double-integrator', 'resonator:F[:ZETA]' or
%                    'low-pass:F'
%
%   observer is a struct with the fields of `poise design --out observer.mat`: the estimator
%   as a discrete system A, B, C, D, Ts with inputs [u(k-1); y(k)] and outputs
%   [z_hat(k); d_hat(k)] (input_names, input_groups, output_names, output_groups), its parts
%   Phi, Gamma, M (the discrete gain), Ad, Bd, L (the continuous gain), Ac, Buc, Bwc, Cy, Cz,
%   Cd, Dyu, Dzu, nx, na, r, q, q_s, R, disturbance_model, discrete_poles, sensor_noise_m;
%   and observer.sys = ss(A, B, C, D, Ts) where the control package is loaded.
%
%       x_hat(k) = Phi x_hat(k-1) + Gamma u(k-1) + M y(k)
%       z_hat(k) = Cz x_hat(k) + Dzu u(k-1),     d_hat(k) = Cd x_hat(k)
%
%   Errors: poise:InvalidArgument for a bad model or option; poise:ObserverDesignError when
%   the design fails (e.g. not detectable).
%
%   Example:
%     [~, fit2] = poise_fit(frf, 'modes', 1);
%     obs = poise_design(fit2, 'fs', 10000, 'noise', 1e-9);
%     [z_hat, d_hat] = poise_observer_run(obs, rec.u, rec.y);
%
%   See also: poise_fit, poise_observer_run, poise_auto.
  if isobject(model)
    model = poise_from_ss(model);
  end
  observer = poise_gateway('design', model, varargin{:});
  if poise_has_control()
    sys = ss(observer.A, observer.B, observer.C, observer.D, observer.Ts);
    sys.InputName = observer.input_names;
    sys.OutputName = observer.output_names;
    observer.sys = sys;
  end
end
