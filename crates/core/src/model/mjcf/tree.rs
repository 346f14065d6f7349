//! The MJCF document as one owned element tree: the XML read by `roxmltree`, each
//! `<include file="…"/>` replaced by the children of the included file's `<mujoco>`
//! root, with the bounds that keep a hostile file from exhausting the stack, memory
//! or the file system's trust:
//!
//! * nesting at most [`MAX_DEPTH`] elements deep and [`MAX_ELEMENTS`] elements in all,
//!   includes nested at most [`MAX_INCLUDE_DEPTH`] files deep, and no file including
//!   itself (directly or through others);
//! * every file read at most [`MAX_FILE_BYTES`](crate::model::xml::MAX_FILE_BYTES)
//!   long, and an included file resolved (after symlinks) inside the main file's folder
//!   unless [`IncludePolicy::Anywhere`] is asked for.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// The deepest element nesting accepted (a body chain of some 500 links).
pub const MAX_DEPTH: usize = 1024;
/// The deepest body nesting accepted.
pub const MAX_BODY_DEPTH: usize = 512;
/// The most elements a document may hold, includes expanded.
pub const MAX_ELEMENTS: usize = crate::model::xml::MAX_ELEMENTS;
/// The deepest chain of included files.
pub const MAX_INCLUDE_DEPTH: usize = 16;

/// Where an `<include>`d file may be.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum IncludePolicy {
    /// Inside the main file's folder tree, after symlinks are resolved (`..` and links
    /// leading out of it are refused).
    #[default]
    ModelFolder,
    /// Anywhere the process may read.
    Anywhere,
    /// No `<include>` at all (a document given as a string without a folder).
    Refuse,
}

/// One element: its tag, attributes in document order, children, and where it came from
/// (file and line, for error messages).
#[derive(Debug, Clone)]
pub(crate) struct Element {
    pub tag: String,
    pub attrs: Vec<(String, String)>,
    pub children: Vec<Element>,
    pub file: std::rc::Rc<str>,
    pub line: u32,
}

impl Element {
    /// An element `tag` with nothing in it, placed where `at` is (for messages).
    pub fn empty(tag: &str, at: &Element) -> Element {
        Element {
            tag: tag.to_string(),
            attrs: Vec::new(),
            children: Vec::new(),
            file: at.file.clone(),
            line: at.line,
        }
    }

    /// The value of attribute `name`, if given.
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }

    /// The children with tag `tag`.
    pub fn children_named<'a>(&'a self, tag: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.tag == tag)
    }

    /// `<tag name="…">` at `file:line`, for messages.
    pub fn describe(&self) -> String {
        match self.attr("name") {
            Some(n) => format!(
                "<{} name=\"{}\"> ({}:{})",
                self.tag, n, self.file, self.line
            ),
            None => format!("<{}> ({}:{})", self.tag, self.file, self.line),
        }
    }
}

/// The error of a malformed document, at `file:line`.
pub(crate) fn parse_error(file: &str, line: u32, message: impl Into<String>) -> Error {
    Error::MjcfParse {
        file: file.to_string(),
        line,
        message: message.into(),
    }
}

/// Reads the document: `text` as the file `file` (shown in messages) at `path`, if it
/// is a file, whose folder includes resolve against (without one they are refused).
pub(crate) fn read(
    text: &str,
    file: &str,
    path: Option<&Path>,
    policy: IncludePolicy,
) -> Result<Element> {
    let real = path.map(canonical).transpose()?;
    let folder = real
        .as_deref()
        .and_then(Path::parent)
        .map(Path::to_path_buf);
    read_document(text, file, folder, real.into_iter().collect(), policy)
}

/// Reads `text` as a document in `folder` (includes resolve there).
pub(crate) fn read_in(
    text: &str,
    file: &str,
    folder: &Path,
    policy: IncludePolicy,
) -> Result<Element> {
    read_document(text, file, Some(canonical(folder)?), Vec::new(), policy)
}

/// [`read`] and [`read_in`]: `text` as file `file` in the canonical `folder` (none:
/// includes refused), `stack` the files already being read.
fn read_document(
    text: &str,
    file: &str,
    folder: Option<PathBuf>,
    stack: Vec<PathBuf>,
    policy: IncludePolicy,
) -> Result<Element> {
    let policy = if folder.is_none() {
        IncludePolicy::Refuse
    } else {
        policy
    };
    let mut state = State {
        count: 0,
        bytes: 0,
        newlines: Vec::new(),
        stack,
        policy,
        root_dir: folder
            .clone()
            .filter(|_| policy == IncludePolicy::ModelFolder),
    };
    let root = state.document(text, file, folder.as_deref(), 0, 0)?;
    if root.tag != "mujoco" {
        return Err(parse_error(
            file,
            root.line,
            format!("the root element is <{}>, not <mujoco>", root.tag),
        ));
    }
    Ok(root)
}

struct State {
    count: usize,
    /// The bytes of every file read so far (includes repeated count each time).
    bytes: usize,
    /// The byte offsets of the newlines of the documents being read, innermost last (a
    /// line number is a binary search, not a scan from the start).
    newlines: Vec<Vec<usize>>,
    /// The files being read, outermost first (include cycles).
    stack: Vec<PathBuf>,
    policy: IncludePolicy,
    /// The folder includes must stay in ([`IncludePolicy::ModelFolder`]).
    root_dir: Option<PathBuf>,
}

fn canonical(p: &Path) -> Result<PathBuf> {
    p.canonicalize().map_err(|e| Error::Io {
        path: p.display().to_string(),
        message: e.to_string(),
    })
}

impl State {
    fn document(
        &mut self,
        text: &str,
        file: &str,
        folder: Option<&Path>,
        include_depth: usize,
        depth: usize,
    ) -> Result<Element> {
        let options = roxmltree::ParsingOptions {
            allow_dtd: false,
            nodes_limit: u32::try_from(MAX_ELEMENTS * 2).unwrap_or(u32::MAX),
            ..Default::default()
        };
        self.bytes += text.len();
        if self.bytes as u64 > crate::model::xml::MAX_FILE_BYTES {
            return Err(parse_error(
                file,
                1,
                format!(
                    "the document and its includes hold more than {} MiB in all",
                    crate::model::xml::MAX_FILE_BYTES >> 20
                ),
            ));
        }
        let doc = roxmltree::Document::parse_with_options(text, options)
            .map_err(|e| parse_error(file, e.pos().row, e.to_string()))?;
        let file_rc: std::rc::Rc<str> = file.into();
        self.newlines.push(
            text.bytes()
                .enumerate()
                .filter(|(_, c)| *c == b'\n')
                .map(|(i, _)| i)
                .collect(),
        );
        let root = self.convert(doc.root_element(), &file_rc, folder, depth, include_depth);
        self.newlines.pop();
        root
    }

    /// The line of byte offset `at` in the document being read.
    fn line_at(&self, at: usize) -> u32 {
        let n = self
            .newlines
            .last()
            .map_or(0, |nl| nl.partition_point(|&p| p < at));
        u32::try_from(n + 1).unwrap_or(u32::MAX)
    }

    fn convert(
        &mut self,
        node: roxmltree::Node<'_, '_>,
        file: &std::rc::Rc<str>,
        folder: Option<&Path>,
        depth: usize,
        include_depth: usize,
    ) -> Result<Element> {
        let line = self.line_at(node.range().start);
        if depth > MAX_DEPTH {
            return Err(parse_error(
                file,
                line,
                format!("elements nested more than {MAX_DEPTH} deep"),
            ));
        }
        self.count += 1;
        if self.count > MAX_ELEMENTS {
            return Err(parse_error(
                file,
                line,
                format!("more than {MAX_ELEMENTS} elements"),
            ));
        }
        let mut el = Element {
            tag: node.tag_name().name().to_string(),
            attrs: node
                .attributes()
                .map(|a| (a.name().to_string(), a.value().to_string()))
                .collect(),
            children: Vec::new(),
            file: file.clone(),
            line,
        };
        for child in node.children().filter(|c| c.is_element()) {
            if child.tag_name().name() == "include" {
                let included = self.include(child, file, folder, depth, include_depth)?;
                el.children.extend(included);
            } else {
                el.children
                    .push(self.convert(child, file, folder, depth + 1, include_depth)?);
            }
        }
        Ok(el)
    }

    /// The children of the `<mujoco>` root of the file an `<include>` names.
    fn include(
        &mut self,
        node: roxmltree::Node<'_, '_>,
        file: &std::rc::Rc<str>,
        folder: Option<&Path>,
        depth: usize,
        include_depth: usize,
    ) -> Result<Vec<Element>> {
        let line = self.line_at(node.range().start);
        let err = |m: String| parse_error(file, line, m);
        let Some(name) = node.attribute("file") else {
            return Err(err("<include> without a file attribute".into()));
        };
        let (IncludePolicy::ModelFolder | IncludePolicy::Anywhere, Some(folder)) =
            (self.policy, folder)
        else {
            return Err(err(format!(
                "<include file=\"{name}\">: includes are not allowed here (a document read from a string has no folder to resolve them in)"
            )));
        };
        if include_depth + 1 > MAX_INCLUDE_DEPTH {
            return Err(err(format!(
                "<include file=\"{name}\">: includes nested more than {MAX_INCLUDE_DEPTH} files deep"
            )));
        }
        let path = folder.join(name);
        let real = canonical(&path)?;
        if let Some(root) = &self.root_dir {
            if !real.starts_with(root) {
                return Err(err(format!(
                    "<include file=\"{name}\">: resolves to '{}', outside the model's folder '{}' (IncludePolicy::Anywhere allows it)",
                    real.display(),
                    root.display()
                )));
            }
        }
        if self.stack.contains(&real) {
            return Err(err(format!(
                "<include file=\"{name}\">: includes itself (through {})",
                self.stack
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(" → ")
            )));
        }
        let text = crate::model::xml::read_bounded(&real)?;
        self.stack.push(real.clone());
        let shown = path.display().to_string();
        let sub_folder = real.parent().map(Path::to_path_buf);
        let root = self.document(
            &text,
            &shown,
            sub_folder.as_deref(),
            include_depth + 1,
            depth,
        )?;
        self.stack.pop();
        // `mujocoinclude` is the root older files give an included file.
        if root.tag != "mujoco" && root.tag != "mujocoinclude" {
            return Err(parse_error(
                &shown,
                root.line,
                format!("an included file's root is <{}>, not <mujoco>", root.tag),
            ));
        }
        Ok(root.children)
    }
}

/// `el` written back as XML (its includes already in place): what
/// [`expand_file`](super::expand_file) returns.
pub(crate) fn to_xml(el: &Element) -> String {
    fn escape(s: &str, out: &mut String) {
        for c in s.chars() {
            match c {
                '&' => out.push_str("&amp;"),
                '<' => out.push_str("&lt;"),
                '>' => out.push_str("&gt;"),
                '"' => out.push_str("&quot;"),
                _ => out.push(c),
            }
        }
    }
    fn write(el: &Element, depth: usize, out: &mut String) {
        for _ in 0..depth {
            out.push_str("  ");
        }
        out.push('<');
        out.push_str(&el.tag);
        for (k, v) in &el.attrs {
            out.push(' ');
            out.push_str(k);
            out.push_str("=\"");
            escape(v, out);
            out.push('"');
        }
        if el.children.is_empty() {
            out.push_str("/>\n");
            return;
        }
        out.push_str(">\n");
        for c in &el.children {
            write(c, depth + 1, out);
        }
        for _ in 0..depth {
            out.push_str("  ");
        }
        out.push_str("</");
        out.push_str(&el.tag);
        out.push_str(">\n");
    }
    let mut out = String::new();
    write(el, 0, &mut out);
    out
}
