-- Version 2: each job's fencing token, one more at each start; a worker's outcome is stored
-- only under the token its start returned, so a worker whose job was started again elsewhere
-- (recovered by another replica) cannot write over it. Additive: version-1 binaries ignore it.
ALTER TABLE jobs ADD COLUMN fence BIGINT NOT NULL DEFAULT 0;
