//! Aviary interfaces: math aliases, messages, schemas, topic names, scenario types and
//! (feature `bus`) the typed iceoryx2 bus.

pub mod math;
