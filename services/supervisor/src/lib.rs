//! aviary-supervisor
