//! The daemon as the panel sees it: `rtd`'s command client and decimating scope.
pub use crate::standin::{client, scope};
