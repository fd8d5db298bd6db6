-- Who submitted a job through the API (an API key's fingerprint or the client's IP address),
-- for the per-client queue limit. NULL for a study's cases and for jobs from before this column.
ALTER TABLE jobs ADD COLUMN client TEXT;
CREATE INDEX jobs_client ON jobs (client, status);
