function poise_write_record(file, rec)
% POISE_WRITE_RECORD  Writes a record struct as a poise record file (.mat or .csv).
%
%   poise_write_record('my_experiment.mat', rec)
%
%   rec is a struct with the fields of docs/formats.md (fs, period, excited, r, u, y, z, d,
%   the names); it is checked as poise_frf checks a record and written whole or not at all,
%   in the layout `poise experiment` writes (MAT v5, or CSV with full precision).
%
%   Example:
%     rec = struct('fs', 10000, 'period', 0, 'u', u, 'y', y);   % your measurements
%     rec.u_names = {'u1', 'u2', 'u3', 'u4'};
%     poise_write_record('run_1.csv', rec);                     % poise frf --lpm run_1.csv
%
%   See also: poise_read_record.
  poise_gateway('write_record', file, rec);
end
