//! One self-contained HTML page: inline CSS, figures inline as SVG, no
//! script, no external resource of any kind, so it opens from a file with
//! no network.

use std::fmt::Write as _;

use crate::figures::Figure;
use crate::tables::Table;

/// Escapes text for HTML.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

const STYLE: &str = "body{font-family:sans-serif;margin:24px auto;max-width:1180px;color:#222;line-height:1.4}\
h1{font-size:26px}h2{font-size:21px;margin-top:36px;border-bottom:1px solid #ccc}h3{font-size:17px;margin-top:24px}\
table{border-collapse:collapse;font-size:13px;margin:8px 0}th,td{border:1px solid #ccc;padding:3px 6px;text-align:right}\
th{background:#f0f0f0}td:first-child,th:first-child{text-align:left}\
figure{margin:16px 0;display:block}figure svg{max-width:100%;height:auto;border:1px solid #eee}\
figcaption{font-size:14px;color:#444;margin-top:4px}pre{background:#f6f6f6;padding:8px;overflow:auto;font-size:12px}\
.wide{overflow-x:auto}.bad{color:#b00}.scroll{max-height:420px;overflow:auto}";

/// Builds a page block by block.
#[derive(Debug, Default)]
pub struct Page {
    title: String,
    body: String,
    figures: usize,
}

/// The SVG text without an XML prolog, its clip/element ids made unique
/// with `prefix` (pages inline several pictures with the same ids).
fn inline_svg(svg: &str, prefix: &str) -> String {
    let start = svg.find("<svg").unwrap_or(0);
    let svg = &svg[start..];
    if svg.contains("id=\"") {
        let mut out = svg.to_owned();
        let ids: Vec<String> = svg
            .match_indices("id=\"")
            .filter_map(|(i, _)| svg[i + 4..].split('"').next().map(str::to_owned))
            .collect();
        for id in ids {
            out = out
                .replace(&format!("id=\"{id}\""), &format!("id=\"{prefix}-{id}\""))
                .replace(&format!("url(#{id})"), &format!("url(#{prefix}-{id})"));
        }
        out
    } else {
        svg.to_owned()
    }
}

impl Page {
    /// A page with this title (also its first heading).
    pub fn new(title: &str) -> Self {
        Self {
            title: title.to_owned(),
            body: format!("<h1>{}</h1>\n", escape(title)),
            figures: 0,
        }
    }

    /// A section heading.
    pub fn heading(&mut self, text: &str) {
        let _ = writeln!(self.body, "<h2>{}</h2>", escape(text));
    }

    /// A heading inside a section.
    pub fn subheading(&mut self, text: &str) {
        let _ = writeln!(self.body, "<h3>{}</h3>", escape(text));
    }

    /// A paragraph of text.
    pub fn para(&mut self, text: &str) {
        let _ = writeln!(self.body, "<p>{}</p>", escape(text));
    }

    /// A paragraph `text` followed by a link to `href` shown as `label`.
    pub fn link(&mut self, text: &str, label: &str, href: &str) {
        let _ = writeln!(
            self.body,
            "<p>{} <a href=\"{}\">{}</a></p>",
            escape(text),
            escape(href),
            escape(label)
        );
    }

    /// A paragraph shown as a warning.
    pub fn warning(&mut self, text: &str) {
        let _ = writeln!(self.body, "<p class=\"bad\">{}</p>", escape(text));
    }

    /// A bulleted list.
    pub fn list(&mut self, items: &[String]) {
        self.body.push_str("<ul>\n");
        for i in items {
            let _ = writeln!(self.body, "<li>{}</li>", escape(i));
        }
        self.body.push_str("</ul>\n");
    }

    /// A table, in a scrolling box when `scroll`.
    pub fn table(&mut self, id: &str, t: &Table, scroll: bool) {
        let _ = write!(
            self.body,
            "<div class=\"{}\"><table id=\"{}\"><thead><tr>",
            if scroll { "wide scroll" } else { "wide" },
            escape(id)
        );
        for h in &t.header {
            let _ = write!(self.body, "<th>{}</th>", escape(h));
        }
        self.body.push_str("</tr></thead><tbody>\n");
        for row in &t.rows {
            self.body.push_str("<tr>");
            for c in row {
                let _ = write!(self.body, "<td>{}</td>", escape(c));
            }
            self.body.push_str("</tr>\n");
        }
        self.body.push_str("</tbody></table></div>\n");
    }

    /// Preformatted text (a config) in a collapsed block.
    pub fn pre(&mut self, summary: &str, text: &str) {
        let _ = writeln!(
            self.body,
            "<details><summary>{}</summary><pre>{}</pre></details>",
            escape(summary),
            escape(text)
        );
    }

    /// A figure, inline, with its caption.
    pub fn figure(&mut self, f: &Figure) {
        self.figures += 1;
        let _ = writeln!(
            self.body,
            "<figure class=\"figure\" id=\"fig-{}\">{}<figcaption>{}</figcaption></figure>",
            escape(&f.name),
            inline_svg(&f.svg, &format!("f{}", self.figures)),
            escape(&f.caption)
        );
    }

    /// Number of figures added.
    pub fn figure_count(&self) -> usize {
        self.figures
    }

    /// The page.
    pub fn finish(&self) -> String {
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n{}</body>\n</html>\n",
            escape(&self.title),
            self.body
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_of_inlined_pictures_are_made_unique() {
        let svg = "<?xml version=\"1.0\"?><svg><clipPath id=\"world\"/><g clip-path=\"url(#world)\"/></svg>";
        let s = inline_svg(svg, "p1");
        assert_eq!(
            s,
            "<svg><clipPath id=\"p1-world\"/><g clip-path=\"url(#p1-world)\"/></svg>"
        );
    }

    #[test]
    fn the_page_has_no_script_and_escapes_text() {
        let mut p = Page::new("a <b> & c");
        p.para("x < y");
        let html = p.finish();
        assert!(html.contains("a &lt;b&gt; &amp; c") && html.contains("x &lt; y"));
        assert!(!html.contains("<script"));
    }
}
