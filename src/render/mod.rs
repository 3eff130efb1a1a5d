//! Pictures: a small RGB canvas written as PNG, the world drawing, and the learned
//! concepts drawn on the learned map.

mod canvas;
mod concepts;
mod curves;
mod view;
mod world;

pub use canvas::{Canvas, Rgb};
pub use concepts::{ellipse, render_concepts};
pub use curves::render_curves;
pub use view::View;
pub use world::render_world;
