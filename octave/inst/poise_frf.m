function frf = poise_frf(varargin)
% POISE_FRF  Closed-loop FRF with 95 % bounds from experiment records (poise frf).
%
%   frf = poise_frf(rec1, rec2, ..., 'transient', P, 'level', L)
%
%   Estimates the closed-loop FRF P = Y U^-1 line by line from periodic SIMO records, one per
%   input of [u; d], by period averaging, with the covariance of every line and 95 % bounds;
%   the same computation as `poise frf RECORDS --transient P`.
%
%   Records are structs with the fields of poise's record files (docs/formats.md): fs (Hz),
%   period (samples), excited (name or 1-based index of the excited input), r (N x 1), u
%   (N x nu), y (N x ny), and where you have them z (N x nz), d (N x nd), u_names, y_names,
%   z_names, d_names (cell arrays of strings) -- so rec = load('exp/experiment_1_u1.mat')
%   is one. A struct array, a cell array of structs, or file names (as glob('exp/*.mat')
%   returns) also work.
%
%   Options:
%     'transient'  periods dropped at the start of every record (default 0)
%     'level'      confidence level of the bounds (default 0.95)
%
%   frf is a struct with the fields of `poise frf --out frf.mat`:
%     freq_hz (K x 1), G (p x m x K complex), bound (p x m x K, 95 % radius), covariance
%     ((pm) x (pm) x K complex, of vec G), periods, level, radius_factor, fs, input_names,
%     input_groups, output_names, output_groups, noise_level (p x m), output_noise_std
%     (p x 1, the sensor noise from the period-to-period scatter), output_noise_band_hz,
%     warnings; and frf.frd, an frd object (frequencies in rad/s), where the control package
%     is loaded.
%
%   A bad record is refused with error identifier poise:InvalidArgument and a message that
%   names the record and the field ("poise_frf: record 2: field 'y': ...").
%
%   Example:
%     files = glob('exp/*.mat');
%     frf = poise_frf(files, 'transient', 1);
%     semilogx(frf.freq_hz, 20*log10(abs(squeeze(frf.G(1, 1, :)))));
%
%   See also: poise_fit, poise_auto, poise_read_record.
  frf = poise_gateway('frf', varargin{:});
  if poise_has_control()
    f = frd(frf.G, 2*pi*frf.freq_hz);
    f.InputName = frf.input_names;
    f.OutputName = frf.output_names;
    frf.frd = f;
  end
end
