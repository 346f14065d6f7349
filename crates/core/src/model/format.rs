//! The model file formats and loading a file of either: URDF, or MJCF (MuJoCo's XML),
//! told apart by the root element.

use std::path::Path;

use super::{Model, ModelBuilder};
use crate::error::{Error, Result};

/// A model description format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// URDF (`<robot>`).
    Urdf,
    /// MJCF (`<mujoco>`).
    Mjcf,
}

impl Format {
    /// The format of description `text`: its root element's name (after the XML
    /// declaration, comments and processing instructions).
    pub fn of_text(text: &str) -> Result<Format> {
        let mut rest = text.trim_start_matches('\u{feff}');
        loop {
            rest = rest.trim_start();
            if let Some(r) = rest.strip_prefix("<?") {
                rest = r.split_once("?>").map(|(_, r)| r).unwrap_or("");
            } else if let Some(r) = rest.strip_prefix("<!--") {
                rest = r.split_once("-->").map(|(_, r)| r).unwrap_or("");
            } else if let Some(r) = rest.strip_prefix("<!") {
                rest = r.split_once('>').map(|(_, r)| r).unwrap_or("");
            } else {
                break;
            }
        }
        let name: String = rest
            .strip_prefix('<')
            .unwrap_or("")
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':' || *c == '-')
            .collect();
        match name.as_str() {
            "robot" => Ok(Format::Urdf),
            "mujoco" => Ok(Format::Mjcf),
            other => Err(Error::UrdfParse {
                message: format!(
                    "the root element is <{other}>: neither a URDF (<robot>) nor an MJCF (<mujoco>) description"
                ),
            }),
        }
    }
}

impl ModelBuilder {
    /// A builder holding the robot of the URDF or MJCF file at `path` (the format told by
    /// its root element).
    pub fn from_file(path: impl AsRef<Path>) -> Result<ModelBuilder> {
        let path = path.as_ref();
        let text = super::xml::read_bounded(path)?;
        match Format::of_text(&text)? {
            Format::Urdf => ModelBuilder::from_urdf_str(&text),
            Format::Mjcf => ModelBuilder::from_mjcf_file(path),
        }
    }
}

impl Model {
    /// Loads a URDF or MJCF file with the default options ([`ModelBuilder::from_file`]).
    pub fn from_file(path: impl AsRef<Path>) -> Result<Model> {
        ModelBuilder::from_file(path)?.build()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_root_element_tells_the_format() {
        assert_eq!(
            Format::of_text("<?xml version=\"1.0\"?>\n<!-- c --><robot name='r'/>").unwrap(),
            Format::Urdf
        );
        assert_eq!(
            Format::of_text("\n<mujoco model='m'>").unwrap(),
            Format::Mjcf
        );
        assert!(Format::of_text("<sdf/>").is_err());
        assert!(Format::of_text("").is_err());
    }
}
