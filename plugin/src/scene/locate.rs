//! Where a field of a scene is written: a small structural RON reader that maps a field path
//! (`lights[2].cookie.path`) to its 1-based line and column in the text.
//!
//! Consumes RON text (already accepted by `ron`, but any text is safe: a malformed one gives
//! `None`, never a panic) and a path of `.field` and `[index]` steps; produces the position of
//! the deepest step that is written in the text: the field's key (`path:`), or a list
//! element's first character. A field left at its default is not written, so its position is
//! that of the entry holding it. The reader follows the nesting — parentheses, lists, maps,
//! strings, comments — so a position never depends on what a name or a value looks like
//! (two lights with one name, an unnamed light, a `path:` of another object).
//!
//! Transparent wrappers are looked through when a step does not match at their level: an
//! enum variant or a named struct (`Point(...)`, `Gltf(...)`, `SceneDesc(...)`), `Some(...)`,
//! and a single-element group (`Point((name: ...))` without `unwrap_variant_newtypes`).

/// Nesting deeper than this is not read (ron's own limit is lower).
const MAX_DEPTH: usize = 256;

/// 1-based (line, column) of `path` in `text`, or of its deepest written ancestor; `None` if
/// the text cannot be read or not even the path's first step is written.
pub fn locate_path(text: &str, path: &str) -> Option<(usize, usize)> {
    let steps = parse_path(path)?;
    let root = Reader::new(text).document()?;
    let mut node = &root;
    let mut at = None;
    for step in &steps {
        match find(node, step) {
            Some((offset, child)) => {
                at = Some(offset);
                node = child;
            }
            None => break,
        }
    }
    at.map(|offset| line_col(text, offset))
}

/// 1-based (line, column) of a byte offset (columns count characters).
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

#[derive(Debug, PartialEq)]
enum Step {
    Field(String),
    Index(usize),
}

/// `lights[2].cookie.path` → Field(lights), Index(2), Field(cookie), Field(path).
fn parse_path(path: &str) -> Option<Vec<Step>> {
    let mut steps = Vec::new();
    for part in path.split('.') {
        let (name, mut rest) = part.split_once('[').map_or((part, ""), |(n, r)| (n, r));
        if !name.is_empty() {
            steps.push(Step::Field(name.to_owned()));
        }
        while !rest.is_empty() {
            let (index, after) = rest.split_once(']')?;
            steps.push(Step::Index(index.parse().ok()?));
            rest = after.strip_prefix('[').unwrap_or(after);
        }
    }
    (!steps.is_empty()).then_some(steps)
}

/// A value of the document with the byte offset where it starts.
#[derive(Debug)]
struct Node {
    kind: Kind,
}

#[derive(Debug)]
enum Kind {
    /// A number, string, char, bare identifier (`true`, `Hard`, `None`).
    Leaf,
    /// `Name(...)`: an enum variant, a named struct or `Some(...)`; the group is its contents.
    Named(Box<Node>),
    /// `(...)`: struct fields (`key: value`) and/or tuple elements.
    Group(Vec<Entry>),
    /// `[...]`.
    List(Vec<(usize, Node)>),
    /// `{...}`: read through, never a step target.
    Map,
}

#[derive(Debug)]
enum Entry {
    /// `key: value`, with the key's offset.
    Field(String, usize, Node),
    /// A tuple element.
    Element(Node),
}

/// The child of `node` that `step` names, looking through wrappers.
fn find<'a>(node: &'a Node, step: &Step) -> Option<(usize, &'a Node)> {
    match (&node.kind, step) {
        (Kind::Named(inner), _) => find(inner, step),
        (Kind::List(items), Step::Index(i)) => items.get(*i).map(|(at, n)| (*at, n)),
        (Kind::Group(entries), Step::Field(name)) => {
            for e in entries {
                if let Entry::Field(key, at, value) = e
                    && key == name
                {
                    return Some((*at, value));
                }
            }
            // `Some((path: ...))`, `Point((name: ...))`: one element holding the fields.
            match entries.as_slice() {
                [Entry::Element(inner)] => find(inner, step),
                _ => None,
            }
        }
        (Kind::Group(entries), Step::Index(_)) => match entries.as_slice() {
            [Entry::Element(inner)] => find(inner, step),
            _ => None,
        },
        _ => None,
    }
}

struct Reader<'a> {
    src: &'a [u8],
    pos: usize,
    depth: usize,
}

impl<'a> Reader<'a> {
    fn new(text: &'a str) -> Self {
        Self {
            src: text.as_bytes(),
            pos: 0,
            depth: 0,
        }
    }

    fn peek(&self) -> Option<u8> {
        self.src.get(self.pos).copied()
    }

    fn peek_at(&self, ahead: usize) -> Option<u8> {
        self.src.get(self.pos + ahead).copied()
    }

    /// Skips whitespace, `//` and (nested) `/* */` comments.
    fn skip_trivia(&mut self) -> Option<()> {
        loop {
            match (self.peek(), self.peek_at(1)) {
                (Some(c), _) if c.is_ascii_whitespace() => self.pos += 1,
                (Some(b'/'), Some(b'/')) => {
                    while self.peek().is_some_and(|c| c != b'\n') {
                        self.pos += 1;
                    }
                }
                (Some(b'/'), Some(b'*')) => {
                    self.pos += 2;
                    let mut open = 1;
                    while open > 0 {
                        match (self.peek()?, self.peek_at(1)) {
                            (b'*', Some(b'/')) => {
                                open -= 1;
                                self.pos += 2;
                            }
                            (b'/', Some(b'*')) => {
                                open += 1;
                                self.pos += 2;
                            }
                            _ => self.pos += 1,
                        }
                    }
                }
                _ => return Some(()),
            }
        }
    }

    /// Inner attributes (`#![enable(...)]`), then one value.
    fn document(&mut self) -> Option<Node> {
        self.skip_trivia()?;
        while self.peek() == Some(b'#') {
            while self.peek()? != b']' {
                self.pos += 1;
            }
            self.pos += 1;
            self.skip_trivia()?;
        }
        self.value()
    }

    fn value(&mut self) -> Option<Node> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return None;
        }
        self.skip_trivia()?;
        let kind = match self.peek()? {
            b'(' => self.group()?,
            b'[' => self.list()?,
            b'{' => self.map()?,
            b'"' => {
                self.string()?;
                Kind::Leaf
            }
            b'\'' => {
                self.char_literal()?;
                Kind::Leaf
            }
            b'r' if matches!(self.peek_at(1), Some(b'"' | b'#'))
                && !self.raw_identifier_ahead() =>
            {
                self.pos += 1;
                self.raw_string()?;
                Kind::Leaf
            }
            b'b' if self.peek_at(1) == Some(b'"') => {
                self.pos += 1;
                self.string()?;
                Kind::Leaf
            }
            b'b' if self.peek_at(1) == Some(b'\'') => {
                self.pos += 1;
                self.char_literal()?;
                Kind::Leaf
            }
            b'b' if self.peek_at(1) == Some(b'r')
                && matches!(self.peek_at(2), Some(b'"' | b'#')) =>
            {
                self.pos += 2;
                self.raw_string()?;
                Kind::Leaf
            }
            c if is_ident_start(c) => {
                self.identifier()?;
                self.skip_trivia()?;
                if self.peek() == Some(b'(') {
                    Kind::Named(Box::new(self.value()?))
                } else {
                    Kind::Leaf
                }
            }
            c if c.is_ascii_digit() || matches!(c, b'+' | b'-' | b'.') => {
                while self.peek().is_some_and(|c| {
                    c.is_ascii_alphanumeric() || matches!(c, b'_' | b'.' | b'+' | b'-')
                }) {
                    self.pos += 1;
                }
                Kind::Leaf
            }
            _ => return None,
        };
        self.depth -= 1;
        Some(Node { kind })
    }

    fn raw_identifier_ahead(&self) -> bool {
        self.peek_at(1) == Some(b'#') && self.peek_at(2).is_some_and(is_ident_start)
    }

    /// An identifier (`r#` raw identifiers included); returns it.
    fn identifier(&mut self) -> Option<String> {
        if self.peek() == Some(b'r') && self.raw_identifier_ahead() {
            self.pos += 2;
        }
        let start = self.pos;
        while self.peek().is_some_and(is_ident_continue) {
            self.pos += 1;
        }
        let ident = std::str::from_utf8(&self.src[start..self.pos]).ok()?;
        (!ident.is_empty()).then(|| ident.to_owned())
    }

    /// `"..."` with backslash escapes.
    fn string(&mut self) -> Option<()> {
        self.pos += 1;
        loop {
            match self.peek()? {
                b'\\' => self.pos += 2,
                b'"' => {
                    self.pos += 1;
                    return Some(());
                }
                _ => self.pos += 1,
            }
        }
    }

    /// `#*"..."#*` (the `r` already read).
    fn raw_string(&mut self) -> Option<()> {
        let mut hashes = 0;
        while self.peek() == Some(b'#') {
            hashes += 1;
            self.pos += 1;
        }
        if self.peek()? != b'"' {
            return None;
        }
        self.pos += 1;
        loop {
            if self.peek()? == b'"' && (1..=hashes).all(|k| self.peek_at(k) == Some(b'#')) {
                self.pos += 1 + hashes;
                return Some(());
            }
            self.pos += 1;
        }
    }

    /// `'a'`, `'\n'`, `'\u{1F600}'`.
    fn char_literal(&mut self) -> Option<()> {
        self.pos += 1;
        loop {
            match self.peek()? {
                b'\\' => self.pos += 2,
                b'\'' => {
                    self.pos += 1;
                    return Some(());
                }
                _ => self.pos += 1,
            }
        }
    }

    /// `(` entries `)`: each `key: value` or a bare value, comma-separated.
    fn group(&mut self) -> Option<Kind> {
        self.pos += 1;
        let mut entries = Vec::new();
        loop {
            self.skip_trivia()?;
            if self.peek()? == b')' {
                self.pos += 1;
                return Some(Kind::Group(entries));
            }
            let start = self.pos;
            let field = if is_ident_start(self.peek()?) {
                let key = self.identifier()?;
                self.skip_trivia()?;
                // `key:` but not `key::` (never valid RON, but never a field either).
                if self.peek() == Some(b':') && self.peek_at(1) != Some(b':') {
                    self.pos += 1;
                    Some(key)
                } else {
                    self.pos = start;
                    None
                }
            } else {
                None
            };
            let value = self.value()?;
            entries.push(match field {
                Some(key) => Entry::Field(key, start, value),
                None => Entry::Element(value),
            });
            self.separator(b')')?;
        }
    }

    fn list(&mut self) -> Option<Kind> {
        self.pos += 1;
        let mut items = Vec::new();
        loop {
            self.skip_trivia()?;
            if self.peek()? == b']' {
                self.pos += 1;
                return Some(Kind::List(items));
            }
            let start = self.pos;
            items.push((start, self.value()?));
            self.separator(b']')?;
        }
    }

    fn map(&mut self) -> Option<Kind> {
        self.pos += 1;
        loop {
            self.skip_trivia()?;
            if self.peek()? == b'}' {
                self.pos += 1;
                return Some(Kind::Map);
            }
            self.value()?;
            self.skip_trivia()?;
            if self.peek()? != b':' {
                return None;
            }
            self.pos += 1;
            self.value()?;
            self.separator(b'}')?;
        }
    }

    /// After an entry: `,` or the closing bracket (left for the caller).
    fn separator(&mut self, close: u8) -> Option<()> {
        self.skip_trivia()?;
        match self.peek()? {
            b',' => {
                self.pos += 1;
                Some(())
            }
            c if c == close => Some(()),
            _ => None,
        }
    }
}

fn is_ident_start(c: u8) -> bool {
    c.is_ascii_alphabetic() || c == b'_'
}

fn is_ident_continue(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = r##"#![enable(implicit_some)]
// A comment with "quotes", (brackets and path: keys.
SceneDesc(
    camera: (look_at: (0, 1, 0)),
    lights: [
        Point(name: "lamp", range_m: 6), /* nested /* comment */ path: */
        Point((name: "lamp", cookie: Some((path: r#"a"b.png"#)))),
        Spot(cookie: (scale_m: 2, path: "c).png")),
    ],
    objects: [(name: "x", mesh: Gltf(path: "m.glb")), (mesh: Plane(1, 2), material: (base_color_texture: "t.png"))],
)
"##;

    #[test]
    fn paths_map_to_their_keys_through_wrappers() {
        let at = |p: &str| locate_path(TEXT, p);
        assert_eq!(at("camera.look_at"), Some((4, 14)));
        assert_eq!(at("lights[0]"), Some((6, 9)));
        assert_eq!(at("lights[0].range_m"), Some((6, 29)));
        // Same name twice: the second entry is its own.
        assert_eq!(at("lights[1].name"), Some((7, 16)));
        assert_eq!(at("lights[1].cookie.path"), Some((7, 44)));
        assert_eq!(at("lights[2].cookie.path"), Some((8, 35)));
        assert_eq!(at("objects[0].mesh.path"), Some((10, 38)));
        assert_eq!(at("objects[1].material.base_color_texture"), Some((10, 86)));
    }

    #[test]
    fn unwritten_fields_fall_back_to_their_entry() {
        assert_eq!(locate_path(TEXT, "lights[0].radius_m"), Some((6, 9)));
        assert_eq!(
            locate_path(TEXT, "lights[2].cookie.scroll_m_per_s"),
            Some((8, 14))
        );
        assert_eq!(locate_path(TEXT, "lights[7].range_m"), Some((5, 5)));
        assert_eq!(locate_path(TEXT, "environment.path"), None);
    }

    #[test]
    fn malformed_text_and_paths_give_none() {
        for text in [
            "",
            "(",
            "(a: \"",
            "(a: [1, 2",
            "(a: /* x",
            "(a: r#\"x\")",
            "#![x",
        ] {
            assert_eq!(locate_path(text, "a"), None, "{text}");
        }
        assert_eq!(locate_path(TEXT, "lights[x]"), None);
        assert_eq!(locate_path(TEXT, ""), None);
        let deep = format!("(a: {}1{})", "[".repeat(1000), "]".repeat(1000));
        assert_eq!(locate_path(&deep, "a"), None);
    }

    #[test]
    fn path_steps_parse() {
        assert_eq!(
            parse_path("lights[2].cookie.path").unwrap(),
            [
                Step::Field("lights".into()),
                Step::Index(2),
                Step::Field("cookie".into()),
                Step::Field("path".into()),
            ]
        );
        assert_eq!(parse_path("a[1][2]").unwrap().len(), 3);
    }
}
