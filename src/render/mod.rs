//! Pictures: a small RGB canvas written as PNG, the world drawing, and the learned
//! concepts drawn on the learned map.

pub mod canvas;
pub mod concepts;
pub mod curves;
pub mod view;
pub mod world;

pub use canvas::{Canvas, Rgb};
pub use concepts::{ellipse, render_concepts};
pub use curves::render_curves;
pub use view::View;
pub use world::render_world;
