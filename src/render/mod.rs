//! Pictures: a small RGB canvas written as PNG, and the world drawing.

mod canvas;
mod world;

pub use canvas::{Canvas, Rgb};
pub use world::render_world;
