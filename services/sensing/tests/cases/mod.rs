mod camera;
mod direction;
mod memory;
mod nearest;
mod rate;
