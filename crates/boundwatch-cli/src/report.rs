//! The self-contained HTML report of the demo.

/// "1 alert", "2 alerts".
pub fn count(n: usize, what: &str) -> String {
    if n == 1 {
        format!("1 {what}")
    } else {
        format!("{n} {what}s")
    }
}

/// Escapes text for HTML.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// A section of the report: a heading, paragraphs/tables as HTML, figures as inline SVG.
pub struct Section {
    pub heading: String,
    pub html: String,
    pub figures: Vec<String>,
}

/// A table from a header and rows of cells (already formatted text).
pub fn table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = String::from("<table><thead><tr>");
    for h in header {
        s += &format!("<th>{}</th>", esc(h));
    }
    s += "</tr></thead><tbody>";
    for r in rows {
        s += "<tr>";
        for c in r {
            s += &format!("<td>{}</td>", esc(c));
        }
        s += "</tr>";
    }
    s + "</tbody></table>"
}

/// The whole page.
pub fn page(title: &str, intro: &str, sections: &[Section]) -> String {
    let mut body = String::new();
    for s in sections {
        body += &format!("<section><h2>{}</h2>{}", esc(&s.heading), s.html);
        for f in &s.figures {
            // strip the XML prolog so the SVG can be inlined
            let svg = f.find("<svg").map(|i| &f[i..]).unwrap_or(f);
            body += &format!("<figure>{svg}</figure>");
        }
        body += "</section>";
    }
    format!(
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>{t}</title><style>\
         body{{font-family:system-ui,sans-serif;max-width:1060px;margin:2em auto;padding:0 1em;color:#222}}\
         table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #bbb;padding:4px 10px;text-align:left}}\
         th{{background:#eee}}figure{{margin:1em 0}}figure svg{{max-width:100%;height:auto}}\
         .ok{{color:#176d2c;font-weight:600}}.bad{{color:#b00;font-weight:600}}{fonts}</style></head>\
         <body><h1>{t}</h1>{intro}{body}</body></html>\n",
        t = esc(title),
        fonts = crate::plot::font_css()
    )
}
