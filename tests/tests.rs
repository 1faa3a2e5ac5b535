//! Integration tests: one binary, one module per topic.

mod util;

mod agreement;
mod watertight;
