//! The Spec: a machine model as written, before it is compiled into a `Model`.
//!
//! A `Spec` keeps the model's text exactly, so that every problem `compile` reports names the
//! line of the user's file, and offers a plain-data view of its elements (tag, attributes, each
//! with its line) and lossless edits: `Spec::set` changes one attribute's value in place (the
//! rest of the file, line breaks and comments included, stays as it was), which is how sweeps
//! and studies vary a parameter. Tests build a Spec from a string with `Spec::from_text`, no
//! file needed (a super-element the model names is still read from its file).

use std::path::{Path, PathBuf};

use crate::load::ModelError;

/// A model file's text, with its path (for messages) and the directory its relative file
/// attributes resolve against.
#[derive(Debug, Clone)]
pub struct Spec {
    /// the file it was read from (or the name given to a text), for messages
    pub path: PathBuf,
    /// where relative file attributes (super-elements, ground files) resolve
    pub base_dir: PathBuf,
    text: String,
}

/// An element of the model as written.
#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    /// local name, e.g. `link`, `cylinder`
    pub tag: String,
    /// an extension element (namespace `NAMESPACE`)
    pub flexcut: bool,
    /// 1-based line of its start tag
    pub line: usize,
    /// its attributes in file order
    pub attrs: Vec<Attribute>,
}

/// An attribute as written.
#[derive(Debug, Clone, PartialEq)]
pub struct Attribute {
    /// local name
    pub name: String,
    /// the value, unescaped
    pub value: String,
    /// 1-based line
    pub line: usize,
}

/// Why an edit could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpecError {
    /// the selector matches no element, or more than one, or the attribute is not allowed
    #[error("{0}")]
    Select(String),
    /// the text is not valid XML
    #[error("{path}: not valid XML: {msg}")]
    Xml {
        /// the spec's path
        path: PathBuf,
        /// the parser's message
        msg: String,
    },
}

impl Spec {
    /// Reads a model file.
    pub fn read(path: &Path) -> Result<Spec, ModelError> {
        let text = std::fs::read_to_string(path).map_err(|e| ModelError::Io { path: path.to_path_buf(), err: e })?;
        Ok(Spec::from_text(text, path, path.parent().unwrap_or(Path::new(""))))
    }

    /// A model from its text; `path` names it in messages, `base_dir` resolves its relative
    /// file attributes.
    pub fn from_text(text: impl Into<String>, path: impl Into<PathBuf>, base_dir: impl Into<PathBuf>) -> Spec {
        Spec { path: path.into(), base_dir: base_dir.into(), text: text.into() }
    }

    /// The text as it stands (after any edits).
    pub fn text(&self) -> &str {
        &self.text
    }

    fn doc(&self) -> Result<roxmltree::Document<'_>, SpecError> {
        roxmltree::Document::parse(&self.text).map_err(|e| SpecError::Xml { path: self.path.clone(), msg: e.to_string() })
    }

    /// Every element, in document order.
    pub fn elements(&self) -> Result<Vec<Element>, SpecError> {
        let doc = self.doc()?;
        let line = |pos: usize| doc.text_pos_at(pos).row as usize;
        Ok(doc
            .descendants()
            .filter(|n| n.is_element())
            .map(|n| Element {
                tag: n.tag_name().name().to_string(),
                flexcut: n.tag_name().namespace() == Some(crate::load::NAMESPACE),
                line: line(n.range().start),
                attrs: n.attributes().map(|a| Attribute { name: a.name().to_string(), value: a.value().to_string(), line: line(a.range().start) }).collect(),
            })
            .collect())
    }

    /// Sets attribute `attr` of the element `selector` picks to `value` (added after the tag
    /// name if the element does not have it). Selectors: `NAME` (the element whose `name` is
    /// NAME, sensors excepted, or else the single element of tag NAME, e.g. `solver`),
    /// `TAG:NAME` (by tag and name: a sensor and its element often share a name) and
    /// `TAG[KEY=VALUE]` (by another attribute: drivers have no name, `driver[joint=slew]`).
    pub fn set(&mut self, selector: &str, attr: &str, value: &str) -> Result<(), SpecError> {
        let doc = self.doc()?;
        let node = select(&doc, selector, attr, &self.path)?;
        let edit = match node.attributes().find(|a| a.name() == attr) {
            Some(a) => (a.range_value(), xml_escape(value)),
            None => {
                // a new attribute right after the (possibly prefixed) tag name
                let open = node.range().start + 1;
                let len = self.text[open..].find(|c: char| c.is_whitespace() || c == '/' || c == '>').unwrap_or(0);
                let at = open + len;
                (at..at, format!(" {attr}=\"{}\"", xml_escape(value)))
            }
        };
        self.text.replace_range(edit.0, &edit.1);
        Ok(())
    }

    /// Every relative `file`/`filename` attribute made absolute against `base_dir`, so that the
    /// text can be written elsewhere (a sweep point's directory) and still find its files.
    pub fn absolute_paths(&mut self) -> Result<(), SpecError> {
        // a model named without a directory ("m.urdf") has an empty base: the current directory
        let base = if self.base_dir.as_os_str().is_empty() { Path::new(".") } else { self.base_dir.as_path() };
        let dir = std::path::absolute(base).map_err(|e| SpecError::Select(format!("resolving {}: {e}", self.base_dir.display())))?;
        let doc = self.doc()?;
        let mut edits: Vec<(std::ops::Range<usize>, String)> = Vec::new();
        for n in doc.descendants().filter(|n| n.is_element()) {
            for a in n.attributes().filter(|a| a.name() == "file" || a.name() == "filename") {
                let v = a.value();
                if !v.contains("://") && Path::new(v).is_relative() {
                    edits.push((a.range_value(), xml_escape(&dir.join(v).display().to_string())));
                }
            }
        }
        drop(doc);
        // from the end, so that earlier ranges stay valid
        edits.sort_by_key(|e| std::cmp::Reverse(e.0.start));
        for (r, v) in edits {
            self.text.replace_range(r, &v);
        }
        self.base_dir = dir;
        Ok(())
    }

    /// Every `file`/`filename` attribute that names `old` (as written, or resolved against
    /// `base_dir`) set to `new`; returns how many there were. A design study points its
    /// design's model at the design's own super-element this way.
    pub fn replace_file(&mut self, old: &Path, new: &Path) -> Result<usize, SpecError> {
        let base = if self.base_dir.as_os_str().is_empty() { Path::new(".") } else { self.base_dir.as_path() };
        let resolve = |p: &Path| std::path::absolute(base.join(p)).map(|p| normalise(&p)).ok();
        let target = resolve(old);
        let doc = self.doc()?;
        let mut edits: Vec<std::ops::Range<usize>> = Vec::new();
        for n in doc.descendants().filter(|n| n.is_element()) {
            for a in n.attributes().filter(|a| a.name() == "file" || a.name() == "filename") {
                if target.is_some() && resolve(Path::new(a.value())) == target {
                    edits.push(a.range_value());
                }
            }
        }
        drop(doc);
        edits.sort_by_key(|e| std::cmp::Reverse(e.start));
        let n = edits.len();
        for r in edits {
            self.text.replace_range(r, &xml_escape(&new.display().to_string()));
        }
        Ok(n)
    }
}

/// `a/b/../c` as `a/c` (without touching the file system), so that two spellings of a path
/// compare equal.
fn normalise(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            std::path::Component::ParentDir => {
                out.pop();
            }
            std::path::Component::CurDir => {}
            c => out.push(c),
        }
    }
    out
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('"', "&quot;").replace('<', "&lt;")
}

/// The one element `selector` picks (see `Spec::set`).
fn select<'a, 'i>(doc: &'a roxmltree::Document<'i>, selector: &str, attr: &str, file: &Path) -> Result<roxmltree::Node<'a, 'i>, SpecError> {
    let err = |m: String| SpecError::Select(m);
    if let Some((tag, rest)) = selector.split_once('[') {
        let cond = rest.strip_suffix(']').ok_or_else(|| err(format!("{selector}.{attr}: expected TAG[KEY=VALUE]")))?;
        let (k, v) = cond.split_once('=').ok_or_else(|| err(format!("{selector}.{attr}: expected TAG[KEY=VALUE]")))?;
        let nodes: Vec<_> = doc.descendants().filter(|n| n.is_element() && n.tag_name().name() == tag && n.attribute(k) == Some(v)).collect();
        return match nodes.as_slice() {
            [n] => Ok(*n),
            [] => Err(err(format!("{selector}.{attr}: {} has no <{tag}> with {k}=\"{v}\"", file.display()))),
            _ => Err(err(format!("{selector}.{attr}: {} has {} <{tag}> elements with {k}=\"{v}\"", file.display(), nodes.len()))),
        };
    }
    let (tag, name) = match selector.split_once(':') {
        Some((t, n)) => (Some(t), n),
        None => (None, selector),
    };
    let tag_ok = |n: &roxmltree::Node| tag.map(|t| n.tag_name().name() == t).unwrap_or(n.tag_name().name() != "sensor");
    let by_name: Vec<_> = doc.descendants().filter(|n| n.is_element() && n.attribute("name") == Some(name) && tag_ok(n)).collect();
    let mut nodes = if by_name.is_empty() { doc.descendants().filter(|n| n.is_element() && n.tag_name().name() == name && tag.is_none()).collect::<Vec<_>>() } else { by_name };
    if nodes.len() > 1 {
        // of several elements of that name, the one that has the attribute
        let with: Vec<_> = nodes.iter().copied().filter(|n| n.attribute(attr).is_some()).collect();
        if with.len() == 1 {
            nodes = with;
        }
    }
    match nodes.as_slice() {
        [n] => Ok(*n),
        [] => Err(err(format!("{selector}.{attr}: {} has no element named or tagged '{name}'", file.display()))),
        _ => Err(err(format!("{selector}.{attr}: {} has {} elements named or tagged '{name}'; write TAG:NAME.ATTR (e.g. cylinder:{name}.{attr})", file.display(), nodes.len()))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "<robot name=\"r\" xmlns:flexcut=\"https://flexcut.dev/urdf/1\">\n  <link name=\"a\"/>\n  <flexcut:driver joint=\"slew\" type=\"constant_speed\"\n      speed=\"0.1\"/>\n  <flexcut:solver step=\"1e-3\"/>\n  <flexcut:sensor name=\"lift\" type=\"element\" element=\"lift\"/>\n  <flexcut:cylinder name=\"lift\" bore=\"0.16\"/>\n</robot>\n";

    /// A model named without a directory (`flexcut sweep m.urdf`) has an empty base directory,
    /// which `std::path::absolute` refused: every sweep of such a model failed before it ran.
    #[test]
    fn absolute_paths_of_a_model_named_without_a_directory() {
        let mut s = Spec::from_text("<robot name=\"r\"><flexcut:flexible xmlns:flexcut=\"https://flexcut.dev/urdf/1\" link=\"a\" file=\"b.fxb\"/></robot>", "m.urdf", "");
        s.absolute_paths().unwrap();
        let cwd = std::env::current_dir().unwrap();
        assert!(s.text().contains(&format!("file=\"{}\"", cwd.join("b.fxb").display())), "{}", s.text());
    }

    /// Edits change one value in place: every other byte, and so every line, stays.
    #[test]
    fn set_edits_in_place_and_keeps_every_line() {
        let mut s = Spec::from_text(TEXT, "m.urdf", ".");
        s.set("driver[joint=slew]", "speed", "0.25").unwrap();
        s.set("solver", "duration", "5").unwrap();
        s.set("lift", "bore", "0.2").unwrap();
        assert_eq!(s.text().lines().count(), TEXT.lines().count());
        let e = s.elements().unwrap();
        let attr = |tag: &str, a: &str| e.iter().find(|x| x.tag == tag).unwrap().attrs.iter().find(|x| x.name == a).cloned().unwrap();
        assert_eq!((attr("driver", "speed").value.as_str(), attr("driver", "speed").line), ("0.25", 4));
        assert_eq!(attr("solver", "duration").value, "5");
        assert_eq!(attr("cylinder", "bore").value, "0.2");
        // the sensor of the same name is not picked without its tag
        assert!(e.iter().find(|x| x.tag == "sensor").unwrap().attrs.iter().all(|a| a.name != "bore"));
        assert!(e.iter().all(|x| x.flexcut || x.tag == "robot" || x.tag == "link"));
    }

    /// A design study points its design's model at the design's own super-element: every
    /// spelling of the old path is replaced, other files are not.
    #[test]
    fn replace_file_replaces_every_spelling_of_one_path() {
        let text = "<robot name=\"r\" xmlns:flexcut=\"https://flexcut.dev/urdf/1\"><flexcut:flexible link=\"a\" file=\"p.fxb\"/><flexcut:flexible link=\"b\" file=\"/m/sub/../p.fxb\"/><flexcut:flexible link=\"c\" file=\"q.fxb\"/></robot>";
        let mut s = Spec::from_text(text, "/m/m.urdf", "/m");
        assert_eq!(s.replace_file(Path::new("/m/p.fxb"), Path::new("/d/7f/p.fxb")).unwrap(), 2);
        assert_eq!(s.text().matches("file=\"/d/7f/p.fxb\"").count(), 2, "{}", s.text());
        assert!(s.text().contains("file=\"q.fxb\""));
    }

    #[test]
    fn a_selector_that_picks_nothing_or_several_says_so() {
        let mut s = Spec::from_text(TEXT, "m.urdf", ".");
        assert!(s.set("nosuch", "x", "1").unwrap_err().to_string().contains("no element named or tagged 'nosuch'"));
        assert!(s.set("driver[joint=luff]", "speed", "1").unwrap_err().to_string().contains("no <driver> with joint=\"luff\""));
        let mut two = Spec::from_text(TEXT.replace("<link name=\"a\"/>", "<link name=\"lift\"/>"), "m.urdf", ".");
        assert!(two.set("lift", "x", "1").unwrap_err().to_string().contains("write TAG:NAME.ATTR"));
        two.set("cylinder:lift", "bore", "0.3").unwrap();
    }
}
