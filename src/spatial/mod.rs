//! Neighbour search.

pub mod grid;

pub use grid::SegmentGrid;
