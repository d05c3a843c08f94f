//! The indented XML writer of the report: the layout of quick-xml's indenting writer (one space
//! per level, a leaf's text on its element's line, the XML entities for `< > & ' "`), written
//! straight into one buffer. The report is a megabyte of small leaves; building an event and a
//! string per leaf was most of its cost.

use super::results::AtomicFile;
use std::fmt::{Display, Write as _};
use std::io::Write as _;

/// Text kept before it is handed to the file, when writing to one.
const SPILL_AT: usize = 1 << 16;

/// An XML document being written.
pub struct XmlWriter {
    out: String,
    /// Where `out` goes once it holds [`SPILL_AT`] bytes (a report is a megabyte: a buffer of
    /// its size was ~300 page faults of fresh memory), with the first write error.
    file: Option<(AtomicFile, std::io::Result<()>)>,
    depth: usize,
    /// The last thing written is a leaf's text or an element on the same line: an end tag
    /// follows without a line break.
    inline: bool,
}

impl XmlWriter {
    /// A document in memory ([`XmlWriter::finish`]), starting with the declaration and a
    /// comment (for the tests: the report is written into its file).
    #[cfg(test)]
    pub fn new(comment: &str) -> XmlWriter {
        XmlWriter::with(comment, String::with_capacity(1 << 20), None)
    }

    /// A document written into `file` as it goes ([`XmlWriter::finish_file`]).
    pub fn into_file(comment: &str, file: AtomicFile) -> XmlWriter {
        XmlWriter::with(comment, String::with_capacity(2 * SPILL_AT), Some((file, Ok(()))))
    }

    fn with(comment: &str, mut out: String, file: Option<(AtomicFile, std::io::Result<()>)>) -> XmlWriter {
        out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!--");
        out.push_str(comment);
        out.push_str("-->");
        XmlWriter { out, file, depth: 0, inline: false }
    }

    /// Hands the text so far to the file, if there is one and enough text.
    fn spill(&mut self) {
        if let Some((file, result)) = &mut self.file {
            if self.out.len() >= SPILL_AT {
                if result.is_ok() {
                    *result = file.write_all(self.out.as_bytes());
                }
                self.out.clear();
            }
        }
    }

    fn line(&mut self) {
        // One push of a slice, not one per space: a report has tens of thousands of lines.
        const SPACES: &str = "                                ";
        self.out.push('\n');
        let mut depth = self.depth;
        while depth > 0 {
            let n = depth.min(SPACES.len());
            self.out.push_str(&SPACES[..n]);
            depth -= n;
        }
    }

    fn tag(&mut self, name: &str, attrs: &[(&str, &str)]) {
        self.line();
        self.out.push('<');
        self.out.push_str(name);
        for (k, v) in attrs {
            self.out.push(' ');
            self.out.push_str(k);
            self.out.push_str("=\"");
            escape_into(&mut self.out, v);
            self.out.push('"');
        }
    }

    /// `<name a="v"...>`, its content one level deeper.
    pub fn open(&mut self, name: &str, attrs: &[(&str, &str)]) {
        self.tag(name, attrs);
        self.out.push('>');
        self.depth += 1;
        self.inline = false;
    }

    /// `</name>`.
    pub fn close(&mut self, name: &str) {
        self.depth -= 1;
        if !self.inline {
            self.line();
        }
        self.out.push_str("</");
        self.out.push_str(name);
        self.out.push('>');
        self.inline = false;
        self.spill();
    }

    /// `<name/>` or `<name a="v"/>`.
    pub fn empty(&mut self, name: &str, attrs: &[(&str, &str)]) {
        self.tag(name, attrs);
        self.out.push_str("/>");
        self.inline = false;
    }

    /// `<name>text</name>`, the text escaped.
    pub fn leaf(&mut self, name: &str, text: &str) {
        self.leaf_with(name, |out| escape_into(out, text));
    }

    /// `<name>value</name>` for a value whose text has no markup characters (addresses; integers
    /// go through [`XmlWriter::leaf_int`]).
    pub fn leaf_plain(&mut self, name: &str, value: impl Display) {
        self.leaf_with(name, |out| {
            let _ = write!(out, "{value}");
        });
    }

    /// `<name>v</name>` for an integer.
    pub fn leaf_int(&mut self, name: &str, v: impl itoa::Integer) {
        self.leaf_with(name, |out| out.push_str(itoa::Buffer::new().format(v)));
    }

    /// `<name>text</name>` with the text written by `f` (no markup characters).
    pub fn leaf_with(&mut self, name: &str, f: impl FnOnce(&mut String)) {
        self.open(name, &[]);
        f(&mut self.out);
        self.inline = true;
        self.close(name);
    }

    /// Text inside the open element, escaped.
    pub fn text(&mut self, text: &str) {
        escape_into(&mut self.out, text);
        self.inline = true;
    }

    /// The document of [`XmlWriter::new`], ending with a newline.
    #[cfg(test)]
    pub fn finish(mut self) -> Vec<u8> {
        self.out.push('\n');
        self.out.into_bytes()
    }

    /// The file of [`XmlWriter::into_file`] with the whole document written, not yet committed;
    /// or the first write error.
    pub fn finish_file(mut self) -> std::io::Result<AtomicFile> {
        self.out.push('\n');
        let Some((mut file, result)) = self.file.take() else {
            return Err(std::io::Error::other("finish_file on an XmlWriter made by new"));
        };
        result?;
        file.write_all(self.out.as_bytes())?;
        Ok(file)
    }
}

fn escape_into(out: &mut String, text: &str) {
    let mut rest = text;
    // A byte scan: the five are ASCII, so no character inside a multi-byte one matches.
    while let Some(i) = rest.bytes().position(|b| matches!(b, b'<' | b'>' | b'&' | b'\'' | b'"')) {
        out.push_str(&rest[..i]);
        out.push_str(match rest.as_bytes()[i] {
            b'<' => "&lt;",
            b'>' => "&gt;",
            b'&' => "&amp;",
            b'\'' => "&apos;",
            _ => "&quot;",
        });
        rest = &rest[i + 1..];
    }
    out.push_str(rest);
}

#[cfg(test)]
mod tests {
    use super::*;
    use quick_xml::events::{BytesDecl, BytesStart, BytesText, Event};

    /// A document written into a file as it goes is the document written in memory.
    #[test]
    fn a_document_spilled_into_a_file_is_the_same_document() {
        let dir = iodsim_tests::ScratchDir::new("xml-spill");
        let file = AtomicFile::create(&dir, "s.xml").unwrap();
        let (mut a, mut b) = (XmlWriter::new("c"), XmlWriter::into_file("c", file));
        for w in [&mut a, &mut b] {
            w.open("root", &[]);
            // Several times the spill size.
            for i in 0..20_000 {
                w.leaf_plain("n", i);
            }
            w.close("root");
        }
        let path = b.finish_file().unwrap().commit().unwrap();
        let written = std::fs::read(&path).unwrap();
        assert!(written.len() > 4 * SPILL_AT);
        assert_eq!(written, a.finish());
    }

    /// The same document through quick-xml's indenting writer, event by event.
    #[test]
    fn writes_what_the_quick_xml_indenting_writer_writes() {
        let mut q = quick_xml::Writer::new_with_indent(Vec::new(), b' ', 1);
        let mut w = XmlWriter::new("c");
        q.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None))).unwrap();
        q.write_event(Event::Comment(BytesText::new("c"))).unwrap();
        let mut start = BytesStart::new("a");
        start.push_attribute(("k", "v<\"'&>"));
        q.write_event(Event::Start(start)).unwrap();
        w.open("a", &[("k", "v<\"'&>")]);
        for (name, text) in [("b", "x<y & \"z\" 'q'>"), ("e", "")] {
            q.write_event(Event::Start(BytesStart::new(name))).unwrap();
            q.write_event(Event::Text(BytesText::new(text))).unwrap();
            q.write_event(Event::End(BytesStart::new(name).to_end())).unwrap();
            w.leaf(name, text);
        }
        q.write_event(Event::Empty(BytesStart::new("f"))).unwrap();
        w.empty("f", &[]);
        q.write_event(Event::Start(BytesStart::new("g"))).unwrap();
        q.write_event(Event::Text(BytesText::new("[1, 2]"))).unwrap();
        q.write_event(Event::End(BytesStart::new("g").to_end())).unwrap();
        w.open("g", &[]);
        w.text("[1, 2]");
        w.close("g");
        q.write_event(Event::Start(BytesStart::new("h"))).unwrap();
        q.write_event(Event::End(BytesStart::new("h").to_end())).unwrap();
        w.open("h", &[]);
        w.close("h");
        q.write_event(Event::End(BytesStart::new("a").to_end())).unwrap();
        w.close("a");
        let mut expected = q.into_inner();
        expected.push(b'\n');
        assert_eq!(String::from_utf8(w.finish()).unwrap(), String::from_utf8(expected).unwrap());
    }
}
