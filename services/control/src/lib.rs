//! aviary-control: pure algorithms (no IPC).
