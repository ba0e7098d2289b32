//! aviary-recorder
