//! aviary-sensing: pure algorithms (no IPC).
