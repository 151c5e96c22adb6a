# splitprint::daemon: HTTP API and persistent job queue (later issue).
