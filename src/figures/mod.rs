//! Figures (feature `plot`): the stats and eval plots (`plot`), the landmark and
//! pose overlays (`overlay`), the text shaping they draw with (`text`) and `show`'s
//! sample figures.

pub mod overlay;
pub mod plot;
pub mod show;
pub mod text;
