//! aviary-planning: pure algorithms (no IPC).
