function rec = poise_read_record(file)
% POISE_READ_RECORD  Reads an experiment record file (MAT v5/v7.3 or CSV) with poise's reader.
%
%   rec = poise_read_record('exp/experiment_1_u1.mat')
%   rec = poise_read_record('exp/experiment_1_u1.csv')
%
%   rec is a struct with the fields of docs/formats.md: fs, period, excited (the name of the
%   excited input), r (N x 1, or N x nr: one column per reference), u, y, z, d, u_names,
%   y_names, z_names, d_names, and r_names and position where the file has them. The file is checked as `poise frf` checks it; a bad file is refused
%   with poise:InvalidArgument and a message naming the file and the variable.
%
%   Example:
%     rec = poise_read_record('exp/experiment_1_u1.csv');
%     plot((0:rows(rec.y) - 1) / rec.fs, rec.y);
%
%   See also: poise_write_record, poise_frf.
  rec = poise_gateway('read_record', file);
end
