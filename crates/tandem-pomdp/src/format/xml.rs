//! The one XML reader of tandem's two XML formats (`.pomdpx` and SARSOP's `.policy`): a thin
//! layer over quick-xml's pull parser (elements with the byte offset of their `<`, text
//! content gathered across entity references), the walk both formats make over it
//! ([`XmlReader`]: a root element of a given name, the children of an element, attributes,
//! text, numbers, nothing after the root), and the errors of that level ([`XmlErrorKind`]),
//! which both formats' errors wrap. Byte offsets become 1-based lines and columns only when
//! an error needs them.
//!
//! quick-xml reads a `&str` without copying: element names, attributes and text borrow from
//! the input, so the large tables of a file are tokenised in place.

use std::borrow::Cow;

use quick_xml::Reader;
use quick_xml::events::{BytesStart, Event};

use crate::Shown;
use crate::format::position::line_col;

/// What is wrong with a `.pomdpx` or `.policy` file at the level of its XML.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum XmlErrorKind {
    /// The file is not well-formed XML.
    #[error("malformed XML: {}", Shown(message))]
    Malformed {
        /// The XML parser's message.
        message: String,
    },
    /// The root element is not the format's.
    #[error(
        "the root element is <{}>; a {format} file has <{expected}>",
        Shown(found)
    )]
    WrongRoot {
        /// The root element found.
        found: String,
        /// The format's root element.
        expected: &'static str,
        /// The format, as messages name it.
        format: &'static str,
    },
    /// An element that the format does not allow here.
    #[error(
        "<{}> cannot appear inside <{}> (expected {expected})",
        Shown(element),
        Shown(inside)
    )]
    UnexpectedElement {
        /// The element found.
        element: String,
        /// Its parent element.
        inside: String,
        /// What may appear there.
        expected: &'static str,
    },
    /// Text where only elements may be.
    #[error("text cannot appear directly inside <{}>", Shown(inside))]
    UnexpectedText {
        /// The element holding the text.
        inside: String,
    },
    /// The file ends before an element is closed.
    #[error("the file ends inside <{}>", Shown(inside))]
    UnexpectedEof {
        /// The element left open.
        inside: String,
    },
    /// A required element is missing.
    #[error("<{inside}> has no <{element}>")]
    Missing {
        /// The element missing.
        element: &'static str,
        /// Where it was expected.
        inside: &'static str,
    },
    /// An element that may appear once appears again.
    #[error("<{element}> is given twice in <{inside}>")]
    Repeated {
        /// The element.
        element: &'static str,
        /// Its parent.
        inside: &'static str,
    },
    /// A required attribute is missing.
    #[error("<{element}> has no `{attribute}` attribute")]
    MissingAttribute {
        /// The element.
        element: &'static str,
        /// The attribute.
        attribute: &'static str,
    },
    /// An attribute with a value the format does not allow.
    #[error("<{element} {attribute}=\"{}\">: expected {expected}", Shown(value))]
    BadAttribute {
        /// The element.
        element: &'static str,
        /// The attribute.
        attribute: &'static str,
        /// Its value.
        value: String,
        /// What it may be.
        expected: &'static str,
    },
    /// A token that is not a number.
    #[error("`{}` is not a number", Shown(text))]
    NotANumber {
        /// The token.
        text: String,
    },
    /// NaN or an infinity.
    #[error("`{}` is not a finite number", Shown(text))]
    NotFinite {
        /// The token.
        text: String,
    },
    /// Bytes that are not UTF-8 text.
    #[error("the file is not UTF-8 text")]
    NotUtf8,
}

/// An error at a place of a file: its line and column (1-based, the column in characters)
/// and what is wrong; each format turns it into its own error type.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Located<K> {
    pub(crate) line: usize,
    pub(crate) column: usize,
    pub(crate) kind: K,
}

/// A problem at the level of the pull parser, before it is located.
#[derive(Clone, Debug, PartialEq)]
enum XmlError {
    /// Not well-formed XML (quick-xml's message).
    Malformed { pos: usize, message: String },
    /// An element where only text may be.
    ElementInText {
        pos: usize,
        element: String,
        inside: String,
    },
    /// The input ends before the element is closed.
    Eof { pos: usize, inside: String },
}

/// An element just opened.
pub(crate) struct Element<'a> {
    tag: BytesStart<'a>,
    /// Byte offset of its `<`.
    pub(crate) pos: usize,
    /// `<tag/>`: no content and no end event.
    pub(crate) empty: bool,
}

impl<'a> Element<'a> {
    /// The element's name as written.
    pub(crate) fn name(&self) -> &str {
        self.tag.name().into_inner()
    }

    /// The value of attribute `key`, with entity references resolved, if it is present.
    pub(crate) fn attribute(&self, key: &str) -> Result<Option<String>, String> {
        for attr in self.tag.attributes().with_checks(false) {
            let attr = attr.map_err(|e| e.to_string())?;
            if attr.key.as_ref() == key {
                return attr
                    .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                    .map(|v| Some(v.into_owned()))
                    .map_err(|e| e.to_string());
            }
        }
        Ok(None)
    }
}

/// The text content of an element.
pub(crate) struct Text<'a> {
    /// The content, entity references resolved.
    pub(crate) text: Cow<'a, str>,
    /// Byte offset of the content's first character in the input.
    pub(crate) pos: usize,
}

impl<'a> Text<'a> {
    /// The whitespace-separated tokens of the text with the byte offset of each in the input.
    /// When entity references were resolved the offsets inside the text are no longer those
    /// of the input, so every token is then placed at the start of the text.
    pub(crate) fn tokens(&self) -> impl Iterator<Item = (&str, usize)> + '_ {
        let exact = matches!(self.text, Cow::Borrowed(_));
        let base = self.pos;
        let s: &str = &self.text;
        let bytes = s.as_bytes();
        let mut i = 0;
        std::iter::from_fn(move || {
            while i < bytes.len() && bytes[i].is_ascii_whitespace() {
                i += 1;
            }
            if i == bytes.len() {
                return None;
            }
            let start = i;
            while i < bytes.len() && !bytes[i].is_ascii_whitespace() {
                i += 1;
            }
            Some((&s[start..i], if exact { base + start } else { base }))
        })
    }

    /// The text without surrounding whitespace.
    pub(crate) fn trimmed(&self) -> &str {
        self.text.trim_matches(|c: char| c.is_ascii_whitespace())
    }

    /// The byte offset of the first non-whitespace character (or of the text).
    pub(crate) fn trimmed_pos(&self) -> usize {
        match self.text {
            Cow::Borrowed(s) => {
                self.pos
                    + (s.len()
                        - s.trim_start_matches(|c: char| c.is_ascii_whitespace())
                            .len())
            }
            Cow::Owned(_) => self.pos,
        }
    }
}

/// What [`Xml::next`] found.
enum Node<'a> {
    /// An element opened (or an empty element).
    Start(Element<'a>),
    /// The current element closed; its position is that of `</`.
    End(usize),
    /// Text that is not only whitespace, where elements were expected.
    Text(usize),
    /// The end of the input.
    Eof(usize),
}

/// A pull reader over an XML document held in memory.
struct Xml<'a> {
    reader: Reader<&'a [u8]>,
    /// Bytes skipped before the reader's input (a byte-order mark).
    base: usize,
}

impl<'a> Xml<'a> {
    fn new(src: &'a str) -> Self {
        let base = if src.starts_with('\u{feff}') { 3 } else { 0 };
        let reader = Reader::from_str(&src[base..]);
        Xml { reader, base }
    }

    fn offset(&self) -> usize {
        self.base + self.reader.buffer_position() as usize
    }

    fn event(&mut self) -> Result<(Event<'a>, usize), XmlError> {
        let pos = self.offset();
        match self.reader.read_event() {
            Ok(e) => Ok((e, pos)),
            Err(e) => Err(XmlError::Malformed {
                pos: self.base + self.reader.error_position() as usize,
                message: e.to_string(),
            }),
        }
    }

    /// The next element, end tag, stray text or end of input, skipping the declaration,
    /// comments, processing instructions, a doctype and whitespace.
    fn next(&mut self) -> Result<Node<'a>, XmlError> {
        loop {
            let (event, pos) = self.event()?;
            return Ok(match event {
                Event::Start(tag) => Node::Start(Element {
                    tag,
                    pos,
                    empty: false,
                }),
                Event::Empty(tag) => Node::Start(Element {
                    tag,
                    pos,
                    empty: true,
                }),
                Event::End(_) => Node::End(pos),
                Event::Text(t) => {
                    let raw = t.into_inner();
                    match raw.find(|c: char| !c.is_ascii_whitespace()) {
                        None => continue,
                        Some(i) => Node::Text(pos + i),
                    }
                }
                Event::CData(_) | Event::GeneralRef(_) => Node::Text(pos),
                Event::Eof => Node::Eof(pos),
                Event::Comment(_) | Event::Decl(_) | Event::PI(_) | Event::DocType(_) => {
                    continue;
                }
            });
        }
    }

    /// The text content of `el` up to its end tag; an element inside it is an error.
    fn text(&mut self, el: &Element<'a>) -> Result<Text<'a>, XmlError> {
        let start = self.offset();
        if el.empty {
            return Ok(Text {
                text: Cow::Borrowed(""),
                pos: start,
            });
        }
        let mut text: Option<Cow<'a, str>> = None;
        let mut text_pos = start;
        loop {
            let (event, pos) = self.event()?;
            let piece: Cow<'a, str> = match event {
                Event::Text(t) => t.into_inner(),
                Event::CData(c) => c.into_inner(),
                Event::GeneralRef(r) => {
                    let resolved = match r.resolve_char_ref() {
                        Ok(Some(c)) => c.to_string(),
                        Ok(None) => {
                            let name = r.into_inner();
                            match quick_xml::escape::resolve_predefined_entity(&name) {
                                Some(s) => s.to_string(),
                                None => {
                                    return Err(XmlError::Malformed {
                                        pos,
                                        message: format!("unknown entity `&{name};`"),
                                    });
                                }
                            }
                        }
                        Err(e) => {
                            return Err(XmlError::Malformed {
                                pos,
                                message: e.to_string(),
                            });
                        }
                    };
                    Cow::Owned(resolved)
                }
                Event::End(_) => {
                    return Ok(Text {
                        text: text.unwrap_or(Cow::Borrowed("")),
                        pos: text_pos,
                    });
                }
                Event::Start(tag) | Event::Empty(tag) => {
                    return Err(XmlError::ElementInText {
                        pos,
                        element: tag.name().into_inner().to_string(),
                        inside: el.name().to_string(),
                    });
                }
                Event::Eof => {
                    return Err(XmlError::Eof {
                        pos,
                        inside: el.name().to_string(),
                    });
                }
                Event::Comment(_) | Event::Decl(_) | Event::PI(_) | Event::DocType(_) => continue,
            };
            text = Some(match text {
                None => {
                    text_pos = pos;
                    piece
                }
                Some(mut t) => {
                    t.to_mut().push_str(&piece);
                    t
                }
            });
        }
    }

    /// Skips `el` and everything inside it.
    fn skip(&mut self, el: &Element<'a>) -> Result<(), XmlError> {
        if el.empty {
            return Ok(());
        }
        let mut depth = 1usize;
        loop {
            match self.event()? {
                (Event::Start(_), _) => depth += 1,
                (Event::End(_), _) => {
                    depth -= 1;
                    if depth == 0 {
                        return Ok(());
                    }
                }
                (Event::Eof, pos) => {
                    return Err(XmlError::Eof {
                        pos,
                        inside: el.name().to_string(),
                    });
                }
                _ => {}
            }
        }
    }
}

/// The walk over an XML document that both formats make, with every error located.
pub(crate) struct XmlReader<'a> {
    src: &'a str,
    xml: Xml<'a>,
    /// The byte offset of the last end tag [`XmlReader::child`] met.
    last_end: usize,
}

/// The result of the reader's steps.
pub(crate) type XmlResult<T> = Result<T, Located<XmlErrorKind>>;

impl<'a> XmlReader<'a> {
    /// A reader over `src` (a byte-order mark at its start is skipped).
    pub(crate) fn new(src: &'a str) -> Self {
        XmlReader {
            src,
            xml: Xml::new(src),
            last_end: 0,
        }
    }

    /// `kind` at byte offset `pos`.
    pub(crate) fn at<K>(&self, pos: usize, kind: K) -> Located<K> {
        let (line, column) = line_col(self.src, pos);
        Located { line, column, kind }
    }

    /// An error of `kind` at byte offset `pos`.
    pub(crate) fn err<T, K>(&self, pos: usize, kind: K) -> Result<T, Located<K>> {
        Err(self.at(pos, kind))
    }

    fn located(&self, e: XmlError) -> Located<XmlErrorKind> {
        match e {
            XmlError::Malformed { pos, message } => {
                self.at(pos, XmlErrorKind::Malformed { message })
            }
            XmlError::ElementInText {
                pos,
                element,
                inside,
            } => self.at(
                pos,
                XmlErrorKind::UnexpectedElement {
                    element,
                    inside,
                    expected: "only text",
                },
            ),
            XmlError::Eof { pos, inside } => self.at(pos, XmlErrorKind::UnexpectedEof { inside }),
        }
    }

    /// The root element, which must be called `expected` (`format` names the format in the
    /// message).
    pub(crate) fn root(
        &mut self,
        expected: &'static str,
        format: &'static str,
    ) -> XmlResult<Element<'a>> {
        let root = match self.xml.next().map_err(|e| self.located(e))? {
            Node::Start(el) => el,
            Node::Text(pos) => {
                return self.err(
                    pos,
                    XmlErrorKind::UnexpectedText {
                        inside: "the document".into(),
                    },
                );
            }
            Node::End(pos) | Node::Eof(pos) => {
                return self.err(
                    pos,
                    XmlErrorKind::Malformed {
                        message: "the file has no root element".into(),
                    },
                );
            }
        };
        if root.name() != expected {
            return self.err(
                root.pos,
                XmlErrorKind::WrongRoot {
                    found: root.name().to_string(),
                    expected,
                    format,
                },
            );
        }
        Ok(root)
    }

    /// Checks that nothing but comments and whitespace follows the root element.
    pub(crate) fn end_of_document(&mut self) -> XmlResult<()> {
        match self.xml.next().map_err(|e| self.located(e))? {
            Node::Eof(_) => Ok(()),
            Node::Start(el) => self.err(
                el.pos,
                XmlErrorKind::Malformed {
                    message: format!("<{}> after the root element", el.name()),
                },
            ),
            Node::Text(pos) | Node::End(pos) => self.err(
                pos,
                XmlErrorKind::Malformed {
                    message: "content after the root element".into(),
                },
            ),
        }
    }

    /// The next child element of `inside`, or `None` at its end tag (whose position
    /// [`XmlReader::last_end`] then gives).
    pub(crate) fn child(&mut self, inside: &str) -> XmlResult<Option<Element<'a>>> {
        match self.xml.next().map_err(|e| self.located(e))? {
            Node::Start(el) => Ok(Some(el)),
            Node::End(pos) => {
                self.last_end = pos;
                Ok(None)
            }
            Node::Text(pos) => self.err(
                pos,
                XmlErrorKind::UnexpectedText {
                    inside: inside.to_string(),
                },
            ),
            Node::Eof(pos) => self.err(
                pos,
                XmlErrorKind::UnexpectedEof {
                    inside: inside.to_string(),
                },
            ),
        }
    }

    /// The byte offset of the end tag that last ended [`XmlReader::child`]'s children.
    pub(crate) fn last_end(&self) -> usize {
        self.last_end
    }

    /// The text content of `el`.
    pub(crate) fn text(&mut self, el: &Element<'a>) -> XmlResult<Text<'a>> {
        self.xml.text(el).map_err(|e| self.located(e))
    }

    /// Skips `el` and everything inside it.
    pub(crate) fn skip(&mut self, el: &Element<'a>) -> XmlResult<()> {
        self.xml.skip(el).map_err(|e| self.located(e))
    }

    /// The error for `el` where it cannot appear.
    pub(crate) fn unexpected<T>(
        &self,
        el: &Element<'a>,
        inside: &str,
        expected: &'static str,
    ) -> XmlResult<T> {
        self.err(
            el.pos,
            XmlErrorKind::UnexpectedElement {
                element: el.name().to_string(),
                inside: inside.to_string(),
                expected,
            },
        )
    }

    /// The error for an element `element` that `inside` holds a second time, at `pos`.
    pub(crate) fn repeated<T>(
        &self,
        pos: usize,
        element: &'static str,
        inside: &'static str,
    ) -> XmlResult<T> {
        self.err(pos, XmlErrorKind::Repeated { element, inside })
    }

    /// The error for an element `inside` at `pos` that lacks its `element`.
    pub(crate) fn missing<T>(
        &self,
        pos: usize,
        element: &'static str,
        inside: &'static str,
    ) -> XmlResult<T> {
        self.err(pos, XmlErrorKind::Missing { element, inside })
    }

    /// The value of attribute `name` of `el`, if present.
    pub(crate) fn attribute(
        &self,
        el: &Element<'a>,
        name: &'static str,
    ) -> XmlResult<Option<String>> {
        el.attribute(name)
            .map_err(|message| self.at(el.pos, XmlErrorKind::Malformed { message }))
    }

    /// The value of attribute `attribute` of `el` (called `element` in messages), which must
    /// be present.
    pub(crate) fn required(
        &self,
        el: &Element<'a>,
        element: &'static str,
        attribute: &'static str,
    ) -> XmlResult<String> {
        match self.attribute(el, attribute)? {
            Some(v) => Ok(v),
            None => self.err(
                el.pos,
                XmlErrorKind::MissingAttribute { element, attribute },
            ),
        }
    }

    /// `token` (at byte offset `pos`) as a finite number.
    pub(crate) fn finite(&self, token: &str, pos: usize) -> XmlResult<f64> {
        finite_number(token).or_else(|kind| self.err(pos, kind))
    }
}

/// `token` as a finite number, or why it is not one (the token's text is copied only then).
pub(crate) fn finite_number(token: &str) -> Result<f64, XmlErrorKind> {
    match number(token) {
        Some(v) if v.is_finite() => Ok(v),
        Some(_) => Err(XmlErrorKind::NotFinite {
            text: token.to_string(),
        }),
        None => Err(XmlErrorKind::NotANumber {
            text: token.to_string(),
        }),
    }
}

/// Writes `s` with the five XML special characters escaped.
pub(crate) fn escape(s: &str) -> Cow<'_, str> {
    quick_xml::escape::escape(s)
}

/// Parses a number the way both formats write them: Rust's `f64` grammar, which also accepts
/// C's `printf` output (`1e-05`, `-0`, `1.`). Returns `None` for anything else.
pub(crate) fn number(token: &str) -> Option<f64> {
    // `f64::from_str` also accepts "inf", "infinity" and "nan" in any case: those are
    // numbers, but not finite ones, and the callers refuse them by name.
    token.parse::<f64>().ok()
}
