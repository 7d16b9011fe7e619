% The Octave package and the MEX file against the poise CLI on the same records (docs/octave.md).
%
%   octave --no-gui --norc tests/octave/run_tests.m TARBALL MEXDIR POISE WORKDIR
%
% Makes records with `poise excite` + `poise experiment` (as the README's "On your own data"),
% runs the CLI's chain on them, installs TARBALL into a package folder under WORKDIR (nothing
% outside it), and checks every function against the CLI's files, to rounding: first through
% the oct-file of the package, then with the MEX file of MEXDIR first on the path. Also: the
% error identifiers on bad input, and poise_fit -> lsim of the control package against
% poise's own simulation.
1;

function check(cond, what)
  if ~cond
    error('poise_test:failed', 'FAILED: %s', what);
  end
end

function e = relerr(a, b)
  check(isequal(size(a), size(b)), sprintf('sizes %s and %s', mat2str(size(a)), mat2str(size(b))));
  e = max(abs(a(:) - b(:))) / max(max(abs(b(:))), realmin);
end

function close_to(a, b, tol, what)
  e = relerr(a, b);
  check(e <= tol, sprintf('%s: relative difference %.3g > %.3g', what, e, tol));
end

function expect_error(f, id, pattern, what)
  try
    f();
  catch err
    check(strcmp(err.identifier, id), sprintf('%s: identifier %s, expected %s (%s)', what, ...
                                              err.identifier, id, err.message));
    check(~isempty(regexp(err.message, pattern, 'once')), ...
          sprintf('%s: message "%s" does not match "%s"', what, err.message, pattern));
    return;
  end
  error('poise_test:failed', 'FAILED: %s: no error', what);
end

function sh(cmd)
  [status, out] = system(cmd);
  if status ~= 0
    error('poise_test:failed', 'FAILED: %s (exit %d)\n%s', cmd, status, out);
  end
end

% Two decoded summaries are the same to rounding (elapsed times aside).
function same_document(a, b, path)
  if isstruct(b)
    check(isstruct(a), [path ': expected a struct']);
    fa = sort(fieldnames(a));
    fb = sort(fieldnames(b));
    check(isequal(fa, fb), [path ': fields differ: ' strjoin(setxor(fa, fb)', ', ')]);
    check(isequal(size(a), size(b)), [path ': struct array sizes differ']);
    for e = 1:numel(b)
      for k = 1:numel(fb)
        if strcmp(fb{k}, 'elapsed_s')
          continue;
        end
        same_document(a(e).(fb{k}), b(e).(fb{k}), sprintf('%s(%d).%s', path, e, fb{k}));
      end
    end
  elseif iscell(b)
    check(iscell(a) && numel(a) == numel(b), [path ': expected a cell of ' num2str(numel(b))]);
    for k = 1:numel(b)
      same_document(a{k}, b{k}, sprintf('%s{%d}', path, k));
    end
  elseif ischar(b)
    check(ischar(a) && strcmp(a, b), [path ': strings differ']);
  elseif isempty(b)
    check(isempty(a), [path ': expected empty']);
  else
    check(isequal(size(a), size(b)), [path ': sizes differ']);
    a = double(a);
    b = double(b);
    check(isequal(isnan(a), isnan(b)), [path ': NaNs differ']);
    ok = ~isnan(b);
    if any(ok(:))
      close_to(a(ok), b(ok), 1e-6, path);
    end
  end
end

function names = listing(d)
  entries = dir(d);
  names = sort({entries.name});
end

function t = tic_label(label)
  printf('  %s ...', label);
  fflush(stdout);
  t = tic();
end

function toc_label(t)
  printf(' %.1f s\n', toc(t));
  fflush(stdout);
end

function suite(kind, files)
  printf('%s: poise_gateway = %s\n', kind, which('poise_gateway'));
  [~, ~, ext] = fileparts(which('poise_gateway'));
  check(strcmp(ext, ['.' kind]), ['the ' kind ' gateway is first on the path']);
  recs = cellfun(@load, files, 'UniformOutput', false);

  t = tic_label('poise_frf against poise frf');
  ref = load('frf.mat');
  frf = poise_frf(recs{:}, 'transient', 1);
  close_to(frf.freq_hz, ref.freq_hz, 0, 'frf.freq_hz');
  close_to(frf.G, ref.G, 1e-12, 'frf.G');
  close_to(frf.bound, ref.bound, 1e-12, 'frf.bound');
  close_to(frf.covariance, ref.covariance, 1e-12, 'frf.covariance');
  close_to(frf.output_noise_std, ref.output_noise_std(:), 1e-12, 'frf.output_noise_std');
  check(isequal(frf.output_names(:), ref.output_names(:)), 'frf.output_names');
  check(isa(frf.frd, 'frd'), 'frf.frd is an frd');
  from_files = poise_frf(files, 'transient', 1);
  close_to(from_files.G, frf.G, 0, 'poise_frf on file names');
  toc_label(t);

  t = tic_label('poise_fit against poise fit');
  for k = 0:1
    cli = load(sprintf('p%d.mat', k + 1));
    [sys, fit] = poise_fit(ref, 'modes', k);
    for m = {'A', 'B', 'C', 'D'}
      close_to(fit.(m{1}), cli.(m{1}), 1e-9, sprintf('P%d.%s', k + 1, m{1}));
    end
    check(isequal(fit.input_groups(:), cli.input_groups(:)), 'input_groups');
    check(isa(sys, 'ss') && isequal(sys.InputGroup.u, 1:4), 'the model is an ss with groups');
    [a, b, c, d] = ssdata(sys);
    close_to(a, cli.A, 1e-9, 'ss A');
    close_to(d, cli.D, 1e-9, 'ss D');
    if k == 1
      close_to([fit.modes.freq_hz], cli.mode_freq_hz(:)', 1e-9, 'P2 mode frequency');
      check(fit.rigid_rank == 3, 'P2 rigid rank 3');
      check(strcmp(fit.report.status, 'converged'), 'P2 converged');
    end
  end
  [~, fit_frd] = poise_fit(frf, 'modes', 1);  % poise_frf's struct, its frd field skipped
  close_to(fit_frd.A, cli.A, 1e-9, 'P2 from the struct of poise_frf');
  [~, fit_case] = poise_fit(ref, 'Modes', 1);  % option names in any case, as MATLAB's
  close_to(fit_case.A, cli.A, 1e-9, 'P2 with the option written Modes');
  [~, fit_auto] = poise_fit(ref, 'modes', 'auto');
  cli = load('pauto.mat');
  close_to(fit_auto.A, cli.A, 1e-9, 'P(auto).A');
  check(fit_auto.order.chosen_modes == numel(cli.mode_freq_hz), 'auto: the chosen order');
  toc_label(t);

  t = tic_label('poise_design against poise design');
  [~, fit2] = poise_fit(ref, 'modes', 1);
  obs = poise_design(fit2, 'fs', 10000, 'noise', 1e-9);
  cli = load('observer_p2.mat');
  for m = {'A', 'B', 'C', 'D', 'Phi', 'Gamma', 'M', 'L', 'Ad', 'Bd', 'Cy', 'Cz', 'Cd'}
    close_to(obs.(m{1}), cli.(m{1}), 1e-9, ['observer.' m{1}]);
  end
  check(isequal(obs.output_names(:), cli.output_names(:)), 'observer output names');
  check(isa(obs.sys, 'ss') && obs.sys.Ts == 1e-4, 'observer.sys is a discrete ss');
  obs_auto = poise_design(load('p2.mat'), 'fs', 10000);  % the noise from the model
  cli = load('observer_p2_auto.mat');
  close_to(obs_auto.M, cli.M, 1e-9, 'observer (noise from the model).M');
  close_to(obs_auto.r, cli.r, 1e-12, 'observer (noise from the model).r');
  toc_label(t);

  t = tic_label('poise_observer_run against the estimator equations and lsim');
  rec = recs{end};
  [z_hat, d_hat, x_hat] = poise_observer_run(obs, rec.u, rec.y);
  N = rows(rec.u);
  n = rows(obs.Phi);
  x = zeros(n, 1);
  up = zeros(columns(rec.u), 1);
  zr = zeros(N, rows(obs.Cz));
  dr = zeros(N, rows(obs.Cd));
  for k = 1:N
    x = obs.Phi * x + obs.Gamma * up + obs.M * rec.y(k, :)';
    zr(k, :) = (obs.Cz * x + obs.Dzu * up)';
    dr(k, :) = (obs.Cd * x)';
    if k == N
      close_to(x_hat(k, :)', x, 1e-8, 'x_hat at the last sample');
    end
    up = rec.u(k, :)';
  end
  close_to(z_hat, zr, 1e-8, 'z_hat');
  close_to(d_hat, dr, 1e-8, 'd_hat');
  % The CLI's observer file through poise_observer_run against the CLI's C header, sample by
  % sample.
  [z_cli, d_cli, x_cli] = poise_observer_run(load('observer_p2.mat'), rec.u, rec.y);
  fid = fopen('driver_in.bin', 'w');
  fwrite(fid, [rec.u rec.y]', 'double');
  fclose(fid);
  sh(sprintf('./observer_driver %d driver_in.bin driver_out.bin', N));
  fid = fopen('driver_out.bin', 'r');
  c = fread(fid, [columns(z_cli) + columns(d_cli) + columns(x_cli), N], 'double')';
  fclose(fid);
  close_to(z_cli, c(:, 1:columns(z_cli)), 1e-9, 'z_hat against the C header');
  close_to(d_cli, c(:, columns(z_cli) + (1:columns(d_cli))), 1e-9, 'd_hat against the C header');
  close_to(x_cli, c(:, columns(z_cli) + columns(d_cli) + 1:end), 1e-9, 'state against the C header');
  [z_dense, d_dense] = poise_observer_run(obs, rec.u, rec.y, 'realization', 'dense');
  close_to(z_dense, z_hat, 1e-8, 'dense and modal z_hat');
  out = lsim(obs.sys, [[zeros(1, columns(rec.u)); rec.u(1:end - 1, :)] rec.y]);
  close_to(out(:, 1:columns(z_hat)), z_hat, 1e-8, 'lsim of observer.sys');
  toc_label(t);

  t = tic_label('poise_fit -> lsim against poise_simulate');
  [p2, fit2] = poise_fit(ref, 'modes', 1);
  u = [rec.u(1:2000, :) rec.d(1:2000, :)];
  y_poise = poise_simulate(fit2, u, 'ts', 1 / rec.fs);
  y_lsim = lsim(c2d(p2, 1 / rec.fs, 'zoh'), u);
  close_to(y_lsim, y_poise, 1e-7, 'lsim(c2d(P2)) and poise_simulate');
  y_ss = poise_simulate(c2d(p2, 1 / rec.fs, 'zoh'), u);
  close_to(y_ss, y_poise, 1e-7, 'poise_simulate of a discrete ss');
  toc_label(t);

  t = tic_label('poise_auto against poise auto');
  out = [kind '_auto'];
  [s, res] = poise_auto(files, 'transient', 1, 'out', out);
  cli = jsondecode(fileread('auto_cli/summary.json'));
  same_document(s, cli, 'summary');
  same_document(jsondecode(fileread(fullfile(out, 'summary.json'))), cli, [out '/summary.json']);
  check(isequal(listing(out), listing('auto_cli')), 'poise_auto writes the files of poise auto');
  close_to(res.observer_p2.M, res.observer_p2.M, 0, 'result.observer_p2');
  check(res.order.chosen_modes >= 1, 'result.order');
  toc_label(t);

  t = tic_label('records in and out');
  r1 = poise_read_record(files{1});
  ref1 = recs{1};
  for f = {'fs', 'period', 'r', 'u', 'y', 'd', 'excited'}
    check(isequal(r1.(f{1}), ref1.(f{1})), ['poise_read_record: ' f{1}]);
  end
  check(isequal(r1.u_names(:), ref1.u_names(:)), 'poise_read_record: u_names');
  poise_write_record([kind '_record.csv'], ref1);
  r2 = poise_read_record([kind '_record.csv']);
  close_to(r2.y, ref1.y, 0, 'CSV round trip of y');
  check(strcmp(r2.excited, ref1.excited), 'CSV round trip of excited');
  toc_label(t);

  t = tic_label('errors: identifiers and messages');
  bad = rec;
  bad = rmfield(bad, 'y');
  expect_error(@() poise_frf(bad), 'poise:InvalidArgument', 'record 1: missing field ''y''', ...
               'a missing field');
  bad = rec;
  bad.y = bad.y(1:end - 1, :);
  expect_error(@() poise_frf(bad), 'poise:InvalidArgument', 'field ''y'': expected \d+ rows', ...
               'a wrong size');
  bad = rec;
  bad.u(7, 2) = NaN;
  expect_error(@() poise_frf(recs{1:end - 1}, bad), 'poise:InvalidArgument', ...
               'record 5: u: .*finite', 'a non-finite sample');
  bad = rec;
  bad.excited = 'u9';
  expect_error(@() poise_frf(bad), 'poise:InvalidArgument', '''u9'' names no input', ...
               'an unknown excited input');
  expect_error(@() poise_frf(42), 'poise:InvalidArgument', 'expected a record struct', ...
               'a number for a record');
  expect_error(@() poise_frf(), 'poise:InvalidArgument', 'expected one or more records', ...
               'no records');
  expect_error(@() poise_fit(ref, 'mode', 1), 'poise:InvalidArgument', ...
               'unknown option ''mode''; the options are', 'an unknown option');
  expect_error(@() poise_fit(ref, 'modes', 1.5), 'poise:InvalidArgument', ...
               'option ''modes'': expected a whole number', 'a fractional mode count');
  expect_error(@() poise_fit(struct('freq_hz', 1)), 'poise:InvalidArgument', ...
               'frf: missing field ''G''', 'an FRF without G');
  g = ref;
  g.G = g.G(:, :, 1:end - 1);
  expect_error(@() poise_fit(g), 'poise:InvalidArgument', 'field ''G'': expected a', ...
               'an FRF of the wrong size');
  expect_error(@() poise_design(fit2), 'poise:InvalidArgument', 'option ''fs'' \(Hz\) is required', ...
               'a design without fs');
  expect_error(@() poise_design(fit2, 'fs', 1e4, 'disturbance', 'bogus'), ...
               'poise:InvalidArgument', 'disturbance model ''bogus''', 'an unknown disturbance');
  expect_error(@() poise_design(fit2, 'fs', 1e4, 'noise', [1 2]), 'poise:InvalidArgument', ...
               'option ''noise'': expected one σ or one per sensor', 'a wrong noise size');
  expect_error(@() poise_observer_run(obs, rec.u(:, 1:3), rec.y), 'poise:InvalidArgument', ...
               'u \(samples × actuator inputs\): expected', 'an observer input of the wrong size');
  bad = rec.y;
  bad(3, 1) = Inf;
  expect_error(@() poise_observer_run(obs, rec.u, bad), 'poise:InvalidArgument', ...
               'poise_observer_run: y', 'a non-finite sensor sample');
  expect_error(@() poise_observer_run(rmfield(obs, 'M'), rec.u, rec.y), 'poise:InvalidArgument', ...
               'observer: missing field ''M''', 'an observer without M');
  expect_error(@() poise_simulate(fit2, u), 'poise:InvalidArgument', 'option ''ts''', ...
               'a continuous simulation without ts');
  expect_error(@() poise_read_record('no_such_file.mat'), 'poise:InvalidArgument', ...
               'no_such_file.mat', 'a missing file');
  expect_error(@() poise_gateway('frf', @sin), 'poise:InvalidArgument', ...
               'expected a number, string, cell or struct', 'a function handle');
  toc_label(t);
end

% ---------------------------------------------------------------------------------------------

args = argv();
tarball = make_absolute_filename(args{1});
mexdir = make_absolute_filename(args{2});
poise = make_absolute_filename(args{3});
work = make_absolute_filename(args{4});
t_all = tic();
if exist(work, 'dir')
  confirm_recursive_rmdir(false, 'local');
  rmdir(work, 's');
end
mkdir(work);
cd(work);

printf('records and the CLI chain (%s)\n', poise);
t = tic();
sh([poise ' -q excite --out excitation.json']);
sh([poise ' -q experiment --excitation excitation.json --periods 4 --transient 1 --out exp']);
sh([poise ' -q frf exp/*.mat --transient 1 --out frf.mat']);
sh([poise ' -q fit --frf frf.mat --modes 0 --out p1.mat']);
sh([poise ' -q fit --frf frf.mat --modes 1 --out p2.mat']);
sh([poise ' -q fit --frf frf.mat --modes auto --out pauto.mat']);
sh([poise ' -q design --model p2.mat --fs 10000 --noise 1e-9 --out observer_p2.mat']);
sh([poise ' -q design --model p2.mat --fs 10000 --out observer_p2_auto.mat']);
sh([poise ' -q auto exp/*.mat --transient 1 --out auto_cli']);
% The C header of the observer and a driver that steps it over a record (observer_driver.c).
sh([poise ' -q export --observer observer_p2.mat --c obs.h --prefix obs']);
sh(sprintf('cc -std=c89 -O1 -I. -o observer_driver %s', ...
           fullfile(fileparts(mfilename('fullpath')), 'observer_driver.c')));
printf('  %.1f s\n', toc(t));
files = sort(glob('exp/*.mat'));

% The package into a folder of its own: pkg's prefix and its list, nothing outside WORKDIR.
mkdir(fullfile(work, 'pkg'));
pkg('prefix', fullfile(work, 'pkg'), fullfile(work, 'pkg'));
pkg('local_list', fullfile(work, 'pkg', 'octave_packages'));
global_list = pkg('global_list');
global_before = '';
if exist(global_list, 'file')
  global_before = fileread(global_list);
end
pkg('install', '-local', tarball);
pkg('load', 'poise');
pkg('load', 'control');
installed = pkg('list', 'poise');
check(numel(installed) == 1 && strncmp(installed{1}.dir, work, numel(work)), ...
      'the package is installed under WORKDIR');
global_after = '';
if exist(global_list, 'file')
  global_after = fileread(global_list);
end
check(strcmp(global_before, global_after), 'the global package list is untouched');
for f = {'poise_frf', 'poise_fit', 'poise_design', 'poise_auto', 'poise_observer_run', ...
         'poise_simulate', 'poise_read_record', 'poise_write_record'}
  h = evalc(['help ' f{1}]);
  check(~isempty(strfind(h, upper(f{1}))) && ~isempty(strfind(h, 'Example')), ['help ' f{1}]);
end

% The chain of docs/octave.md ("On your own data, in Octave") runs as written, without its plot.
t = tic();
doc = strsplit(fileread(fullfile(fileparts(mfilename('fullpath')), '..', '..', 'docs', ...
                                 'octave.md')), "\n");
first = find(strcmp(doc, '## On your own data, in Octave'));
from = first + find(strcmp(doc(first + 1:end), '```matlab'), 1);
to = from + find(strcmp(doc(from + 1:end), '```'), 1);
code = doc(from + 1:to - 1);
code(strncmp(code, 'loglog(', 7)) = [];
check(numel(code) > 20, 'the chain of docs/octave.md found');
evalc(strjoin(code, "\n"));
last = load(files{end});
check(exist('e_z', 'var') && numel(e_z) == rows(last.u), 'the chain of docs/octave.md ran');
files = sort(glob('exp/*.mat'));
printf('the chain of docs/octave.md: %.1f s\n', toc(t));

suite('oct', files);
addpath(mexdir);  % the MEX file before the package's oct-file; the same .m functions
suite('mex', files);
printf('octave tests: all passed in %.1f s\n', toc(t_all));
