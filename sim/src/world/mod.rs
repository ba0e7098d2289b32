//! World geometry, collisions and ray-cast sensors (pure).
