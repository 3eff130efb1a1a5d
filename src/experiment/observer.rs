//! What an experiment shows of itself while it runs. The library formats; whoever runs
//! it (the CLI, a notebook, a test) decides what to show.

use crate::engine::{EngineParams, Method, UpdateView};

/// Receives an experiment's progress, its filter updates and its remarks. Every method
/// does nothing unless overridden; [`Quiet`] overrides none.
pub trait Observer: Sync {
    /// `done` of `total` frames of `method` are learned (`done == total` once it ends).
    fn progress(&self, _method: Method, _done: usize, _total: usize) {}
    /// One filter update of an online method (a live viewer follows these).
    fn update(&self, _method: Method, _params: &EngineParams, _view: &UpdateView<'_>) {}
    /// A line worth telling the user: a method's result, a trial kept, a limitation.
    fn note(&self, _line: &str) {}
    /// Whether whoever runs the experiment asks it to stop (a user's Ctrl-C in Python):
    /// asked between units of work, such as utterances.
    fn stopped(&self) -> bool {
        false
    }
}

/// An observer that shows nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Quiet;

impl Observer for Quiet {}
