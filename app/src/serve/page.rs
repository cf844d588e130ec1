//! The page and its script, compiled into the binary (`app/web/`): plain HTML and JavaScript,
//! Canvas2D, nothing fetched from elsewhere. With a recording inlined, the same script plays
//! it offline (the *export HTML* file).

pub const INDEX_HTML: &str = include_str!("../../web/index.html");
pub const WALKER_JS: &str = include_str!("../../web/walker.js");
