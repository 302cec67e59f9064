//! The daemon as the panel sees it: `rtd`'s command client and decimating scope (ordinary
//! processes' APIs: the scope reads in a thread of its own and never blocks the loop).
pub use rtd::{client, scope};
