//! The library side of the `spherize` command: the options it shares with
//! `spherize batch` ([`args`]), mesh readers and writers ([`io`]), spherical texture coordinates ([`uv`]), the distortion picture
//! ([`render`]) and the JSON form of a run's report ([`json`]). Other tools
//! of the project reuse these, and the distortion targets with the figures
//! they are judged against ([`targets`]).

pub mod args;
pub mod io;
pub mod json;
pub mod render;
pub mod targets;
pub mod turn;
pub mod uv;
