//! A study's instructions, Markdown (CommonMark) to HTML for the page. Raw HTML in the
//! Markdown is shown as text, never passed through, and links go only to `http`, `https`,
//! `mailto` or a relative address, so that a study file cannot put a script on the page
//! (the page's content security policy refuses inline scripts besides).

use pulldown_cmark::{CowStr, Event, Options, Parser, Tag, html};

/// Whether a link's address may be followed.
fn safe_url(url: &str) -> bool {
    let lower = url.trim().to_ascii_lowercase();
    match lower.split_once(':') {
        // A colon after a slash, `?` or `#` is not a scheme's.
        Some((scheme, _)) if !scheme.contains(['/', '?', '#']) => {
            matches!(scheme, "http" | "https" | "mailto")
        }
        _ => true,
    }
}

/// The HTML of `markdown`.
pub fn to_html(markdown: &str) -> String {
    let options = Options::ENABLE_TABLES | Options::ENABLE_STRIKETHROUGH;
    let events = Parser::new_ext(markdown, options).map(|event| match event {
        Event::Html(text) | Event::InlineHtml(text) => Event::Text(text),
        Event::Start(Tag::Link {
            link_type,
            dest_url,
            title,
            id,
        }) if !safe_url(&dest_url) => Event::Start(Tag::Link {
            link_type,
            dest_url: CowStr::Borrowed("#"),
            title,
            id,
        }),
        Event::Start(Tag::Image {
            link_type,
            dest_url,
            title,
            id,
        }) if !safe_url(&dest_url) => Event::Start(Tag::Image {
            link_type,
            dest_url: CowStr::Borrowed("#"),
            title,
            id,
        }),
        other => other,
    });
    let mut out = String::with_capacity(markdown.len() * 3 / 2);
    html::push_html(&mut out, events);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_becomes_html() {
        assert_eq!(
            to_html("**Put** every object in the box.\n\n- one\n- two"),
            "<p><strong>Put</strong> every object in the box.</p>\n<ul>\n<li>one</li>\n\
             <li>two</li>\n</ul>\n"
        );
    }

    #[test]
    fn raw_html_is_text_and_script_links_go_nowhere() {
        let html = to_html("<script>alert(1)</script>\n\nhi <b onclick=x>there</b>");
        assert!(!html.contains("<script"), "{html}");
        assert!(!html.contains("<b "), "{html}");
        assert!(html.contains("&lt;script&gt;"), "{html}");
        let html = to_html("[a](javascript:alert(1)) [b](https://x.org) [c](other.html)");
        assert!(!html.contains("javascript"), "{html}");
        assert!(html.contains("href=\"https://x.org\""), "{html}");
        assert!(html.contains("href=\"other.html\""), "{html}");
        assert!(!to_html("[a](JaVaScRiPt:alert(1))").contains("alert"));
        assert!(!to_html("[a]( data:text/html,x)").contains("data:"));
    }
}
