//! The figures' charts: the crate's one SVG plot module ([`crate::plot`]).

pub use crate::plot::{Panel, Series, write_svg};
