//! Errors from reading a Radiance scene.
//!
//! Every error displays as `file:line: what is wrong` (or `file: ...` when no
//! line applies, e.g. a file that cannot be opened; `file: byte N: ...` in
//! binary files). For text produced by a
//! command in the scene (`!genbox`, `!gensky`, a shell command) the "file" is
//! `scene.rad:12 (output of 'cmd')`, so the message still starts with the
//! scene file and the line of the command.

use std::fmt;

/// A position in scene text: the display name of the text and a 1-based line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pos {
    pub file: String,
    pub line: usize,
}

impl fmt::Display for Pos {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.file, self.line)
    }
}

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// A top-level scene file could not be opened or read.
    #[error("{file}: cannot open: {source}")]
    Open {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// Anything wrong at a known place in the scene text.
    #[error("{pos}: {msg}")]
    At { pos: Pos, msg: String },
    /// Anything wrong in a binary file (octree, mesh) at a byte offset.
    #[error("{file}: byte {offset}: {msg}")]
    Binary { file: String, offset: usize, msg: String },
}

impl SceneError {
    pub fn at(file: &str, line: usize, msg: impl Into<String>) -> Self {
        SceneError::At {
            pos: Pos {
                file: file.to_string(),
                line,
            },
            msg: msg.into(),
        }
    }

    pub fn binary(file: &str, offset: usize, msg: impl Into<String>) -> Self {
        SceneError::Binary { file: file.to_string(), offset, msg: msg.into() }
    }

    /// Where the error is, if it has a line.
    pub fn pos(&self) -> Option<&Pos> {
        match self {
            SceneError::At { pos, .. } => Some(pos),
            SceneError::Open { .. } | SceneError::Binary { .. } => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_formats() {
        let e = SceneError::at("a.rad", 7, "unknown primitive type 'xyz'");
        assert_eq!(e.to_string(), "a.rad:7: unknown primitive type 'xyz'");
        assert_eq!(e.pos().map(|p| p.line), Some(7));
        let e = SceneError::Open {
            file: "b.rad".into(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "gone"),
        };
        assert_eq!(e.to_string(), "b.rad: cannot open: gone");
        assert!(e.pos().is_none());
    }
}
