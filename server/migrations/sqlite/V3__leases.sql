-- Version 3: claims with leases. A running job's worker holds a lease (its replica's id and
-- the lease's end, milliseconds since 1970 by the database's clock) that it renews by
-- heartbeat, with the job's progress; a job whose lease ended is claimed again by any worker.
-- Additive: binaries of versions 1 and 2 ignore both columns (a job they start has no lease).
ALTER TABLE jobs ADD COLUMN lease_owner TEXT;
ALTER TABLE jobs ADD COLUMN lease_expires_ms INTEGER;
