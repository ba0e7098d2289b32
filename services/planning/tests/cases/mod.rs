mod closed_loop;
mod mode_switching;
mod properties;
mod reference;
mod rng;
mod sensing_in_the_loop;
mod sphere;
