function [summary, result] = poise_auto(varargin)
% POISE_AUTO  The whole measured-data chain on records alone (poise auto).
%
%   summary = poise_auto(rec1, rec2, ..., 'out', dir)
%   [summary, result] = poise_auto(files, 'transient', 1, 'out', dir)
%
%   From closed-loop records alone: the FRF, P1 and P2 with the rigid-body rank and the
%   number of modes chosen from the data, the sensor noise and r from the records, the two
%   observers, validation -- `poise auto RECORDS --out DIR`; never uses the simulator.
%
%   Records as for poise_frf (structs, a struct array, a cell array, or file names); one
%   periodic record per input of [u; d] for the FRF, further records are scored and
%   validated too. Records given as structs are named record_1, record_2, ... in the
%   summary unless 'names' is given; files by their stem, as the CLI names them.
%
%   Options:
%     'out'        folder to write frf.json, p1.json, p2.json, observer_p1.json,
%                  observer_p2.json, validation.json, report.html and summary.json into, as
%                  the CLI writes them (default: no files)
%     'names'      cell array of record names, one per record
%     'transient'  periods dropped at the start of each record (default 1)
%     'max_modes'  the most modes the search may keep (default 0: no limit)
%     'modes'      P2's number of modes: 'auto' (default) or a count
%     'rank'       rigid-body rank: 'auto' (default) or a count
%     'noise'      sensor noise sigma (m): one value or one per sensor (default: from the
%                  records)
%     'r'          fixed r (m^2 s) for both observers (default: chosen on the records)
%     'r_decades', 'r_points'   the r grid r0 10^(+-D), N points per decade (5, 2)
%     'q', 'q_s'   disturbance random-walk and actuator force noise intensities (1, 1e-8)
%
%   summary is summary.json as a struct (the keys of docs/formats.md, decoded as jsondecode
%   would). result holds frf, p1, p2 (model structs with their fit report), order (the
%   stabilization table), observer_p1, observer_p2 (observer structs as poise_design
%   returns), noise_m, T (the rigid-body map z_RB = T y) and warnings.
%
%   Example:
%     s = poise_auto(glob('exp/*.mat'), 'transient', 1, 'out', 'auto');
%     [s.rigid_rank, s.modes]   % the rigid-body rank and the modes chosen from the data
%     s.modes_hz                % their frequencies (Hz)
%
%   See also: poise_frf, poise_fit, poise_design.
  [summary, result] = poise_gateway('auto', varargin{:});
end
