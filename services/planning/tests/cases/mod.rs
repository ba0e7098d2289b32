mod closed_loop;
mod mode_switching;
mod properties;
mod reference;
mod rng;
mod sphere;
