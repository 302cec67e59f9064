//! The page: one HTML file with its style and script put in at build time (no CDN, no other file:
//! the panel works without a network, and a token in the page's address covers everything).

use crate::server::Reply;

const HTML: &str = include_str!("../assets/index.html");
const CSS: &str = include_str!("../assets/panel.css");
const JS: &[&str] = &[
    include_str!("../assets/plot.js"),
    include_str!("../assets/sections.js"),
    include_str!("../assets/animation.js"),
    include_str!("../assets/scope.js"),
];

/// The page with its style and scripts inline.
pub fn page() -> String {
    HTML.replacen("/*CSS*/", CSS, 1)
        .replacen("/*JS*/", &JS.join("\n"), 1)
}

pub fn index() -> Reply {
    Reply {
        status: 200,
        content_type: "text/html; charset=utf-8",
        body: page().into_bytes(),
    }
}
