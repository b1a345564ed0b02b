//! Tokenizer for Radiance scene text.
//!
//! Follows Radiance's reader (`readobj.c`, `fgetword.c`): between primitives
//! a `#` starts a comment up to the end of the line and a `!` starts a command
//! up to the end of the line (a backslash before the newline continues it);
//! anything else starts a primitive, whose words are separated by any white
//! space. A word that starts with `"` or `'` runs to the matching quote and
//! may contain white space. Inside a primitive `#` and `!` are ordinary
//! characters, as in Radiance.
//!
//! Control characters other than white space are rejected (binary input),
//! and every token carries its 1-based line number.

/// One word of a primitive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tok<'t> {
    /// The word, without surrounding quotes.
    pub text: &'t str,
    pub line: usize,
    pub quoted: bool,
}

/// What comes next at the top level.
#[derive(Debug, PartialEq, Eq)]
pub enum Item<'t> {
    /// A `!command` line, without the `!`; continuation backslash-newlines kept.
    Command { text: &'t str, line: usize },
    /// A primitive starts here; read it with [`Lexer::word`].
    Primitive,
}

#[derive(Debug, PartialEq, Eq)]
pub struct LexError {
    pub line: usize,
    pub msg: String,
}

pub struct Lexer<'t> {
    s: &'t str,
    pos: usize,
    line: usize,
    last_line: usize,
}

fn is_space(c: u8) -> bool {
    matches!(c, b' ' | b'\t' | b'\n' | b'\r' | 0x0b | 0x0c)
}

fn check_char(c: u8, line: usize) -> Result<(), LexError> {
    if (c < 0x20 && !is_space(c)) || c == 0x7f {
        Err(LexError {
            line,
            msg: format!("control character 0x{c:02x} in the scene text (is this a binary file?)"),
        })
    } else {
        Ok(())
    }
}

impl<'t> Lexer<'t> {
    pub fn new(s: &'t str) -> Self {
        Lexer {
            s,
            pos: 0,
            line: 1,
            last_line: 1,
        }
    }

    /// Line of the last token (or command) returned: where a truncated file ends.
    pub fn last_line(&self) -> usize {
        self.last_line
    }

    fn skip_space(&mut self) {
        let b = self.s.as_bytes();
        while let Some(&c) = b.get(self.pos) {
            if !is_space(c) {
                break;
            }
            if c == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
    }

    /// Skips comments and white space; returns the next command, the start of
    /// a primitive, or `None` at the end of the text.
    pub fn next_item(&mut self) -> Result<Option<Item<'t>>, LexError> {
        let b = self.s.as_bytes();
        loop {
            self.skip_space();
            let Some(&c) = b.get(self.pos) else {
                return Ok(None);
            };
            match c {
                b'#' => {
                    while let Some(&c) = b.get(self.pos) {
                        if c == b'\n' {
                            break;
                        }
                        check_char(c, self.line)?;
                        self.pos += 1;
                    }
                }
                b'!' => {
                    let line = self.line;
                    let start = self.pos + 1;
                    self.pos = start;
                    while let Some(&c) = b.get(self.pos) {
                        if c == b'\n' {
                            let before = &b[start..self.pos];
                            let escaped = before.ends_with(b"\\") || before.ends_with(b"\\\r");
                            if !escaped {
                                break;
                            }
                            self.line += 1;
                        } else {
                            check_char(c, self.line)?;
                        }
                        self.pos += 1;
                    }
                    self.last_line = line;
                    let text = self.s[start..self.pos].trim_end_matches('\r');
                    return Ok(Some(Item::Command { text, line }));
                }
                c => {
                    check_char(c, self.line)?;
                    return Ok(Some(Item::Primitive));
                }
            }
        }
    }

    /// The next word of a primitive, or `None` at the end of the text.
    pub fn word(&mut self) -> Result<Option<Tok<'t>>, LexError> {
        self.skip_space();
        let b = self.s.as_bytes();
        let Some(&first) = b.get(self.pos) else {
            return Ok(None);
        };
        let line = self.line;
        if first == b'"' || first == b'\'' {
            let start = self.pos + 1;
            let mut i = start;
            loop {
                let Some(&c) = b.get(i) else {
                    return Err(LexError {
                        line,
                        msg: format!("unterminated quoted string (no closing {})", first as char),
                    });
                };
                if c == first {
                    break;
                }
                if c == b'\n' {
                    self.line += 1;
                } else {
                    check_char(c, self.line)?;
                }
                i += 1;
            }
            self.pos = i + 1;
            self.last_line = line;
            return Ok(Some(Tok {
                text: &self.s[start..i],
                line,
                quoted: true,
            }));
        }
        let start = self.pos;
        while let Some(&c) = b.get(self.pos) {
            if is_space(c) {
                break;
            }
            check_char(c, line)?;
            self.pos += 1;
        }
        self.last_line = line;
        // Stops only at ASCII bytes, so the slice stays on char boundaries.
        Ok(Some(Tok {
            text: &self.s[start..self.pos],
            line,
            quoted: false,
        }))
    }
}

/// Splits a command line into words the way `sh` would, for the simple
/// commands run natively (`xform`, `genbox`, ...). Returns `None` when the
/// line needs a real shell: pipes, redirections, variables, globs, command
/// substitution, unbalanced quotes and the like.
pub fn split_command(cmd: &str) -> Option<Vec<String>> {
    let mut words = Vec::new();
    let mut cur = String::new();
    let mut in_word = false;
    let mut it = cmd.chars();
    while let Some(c) = it.next() {
        match c {
            ' ' | '\t' | '\n' | '\r' => {
                if in_word {
                    words.push(std::mem::take(&mut cur));
                    in_word = false;
                }
            }
            '\\' => match it.next()? {
                '\n' => {}
                d => {
                    cur.push(d);
                    in_word = true;
                }
            },
            '\'' => {
                in_word = true;
                loop {
                    match it.next()? {
                        '\'' => break,
                        d => cur.push(d),
                    }
                }
            }
            '"' => {
                in_word = true;
                loop {
                    match it.next()? {
                        '"' => break,
                        '$' | '`' => return None,
                        '\\' => match it.next()? {
                            d @ ('"' | '\\') => cur.push(d),
                            '\n' => {}
                            '$' | '`' => return None,
                            d => {
                                cur.push('\\');
                                cur.push(d);
                            }
                        },
                        d => cur.push(d),
                    }
                }
            }
            '|' | '&' | ';' | '<' | '>' | '(' | ')' | '$' | '`' | '*' | '?' | '[' | ']' | '{'
            | '}' => return None,
            '#' | '~' if !in_word => return None,
            c => {
                cur.push(c);
                in_word = true;
            }
        }
    }
    if in_word {
        words.push(cur);
    }
    // `VAR=value cmd` is a shell assignment.
    if words.first().is_some_and(|w| w.contains('=')) {
        return None;
    }
    Some(words)
}

/// Splits `a | b | c` into the words of each command, for pipelines of
/// native programs. `None` when any part needs a real shell (see
/// [`split_command`]) or a part is empty; `|` inside quotes does not split.
pub fn split_pipeline(cmd: &str) -> Option<Vec<Vec<String>>> {
    let mut parts = Vec::new();
    let (mut start, mut quote, mut escaped) = (0, None, false);
    for (i, c) in cmd.char_indices() {
        match (quote, c) {
            _ if escaped => escaped = false,
            (Some('\''), '\'') | (Some('"'), '"') => quote = None,
            (Some('"'), '\\') | (None, '\\') => escaped = true,
            (Some(_), _) => {}
            (None, '\'' | '"') => quote = Some(c),
            (None, '|') => {
                parts.push(&cmd[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&cmd[start..]);
    parts
        .into_iter()
        .map(|p| split_command(p).filter(|w| !w.is_empty()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn words(s: &str) -> Vec<(String, usize, bool)> {
        let mut lx = Lexer::new(s);
        let mut out = Vec::new();
        while let Some(t) = lx.word().unwrap() {
            out.push((t.text.to_string(), t.line, t.quoted));
        }
        out
    }

    #[test]
    fn words_lines_and_quotes() {
        let w = words("void plastic\tred\n0\r\n0\n'a b\nc' \"x\" 5");
        let expect = [
            ("void", 1, false),
            ("plastic", 1, false),
            ("red", 1, false),
            ("0", 2, false),
            ("0", 3, false),
            ("a b\nc", 4, true),
            ("x", 5, true),
            ("5", 5, false),
        ];
        assert_eq!(w.len(), expect.len());
        for (got, want) in w.iter().zip(expect) {
            assert_eq!((got.0.as_str(), got.1, got.2), want);
        }
    }

    #[test]
    fn items_comments_and_commands() {
        let s = "# c1\n  !xform -t 1 \\\n 2 3 a.rad\nvoid # not a comment here\n";
        let mut lx = Lexer::new(s);
        assert_eq!(
            lx.next_item().unwrap(),
            Some(Item::Command {
                text: "xform -t 1 \\\n 2 3 a.rad",
                line: 2
            })
        );
        assert_eq!(lx.next_item().unwrap(), Some(Item::Primitive));
        assert_eq!(lx.word().unwrap().unwrap().text, "void");
        let t = lx.word().unwrap().unwrap();
        assert_eq!((t.text, t.line), ("#", 4));
        assert_eq!(lx.last_line(), 4);
    }

    #[test]
    fn rejects_control_bytes_and_open_quotes() {
        let mut lx = Lexer::new("void\nplas\u{1}tic");
        lx.word().unwrap();
        assert_eq!(lx.word().unwrap_err().line, 2);
        let mut lx = Lexer::new("\n\n\"abc\ndef");
        let e = lx.word().unwrap_err();
        assert_eq!(e.line, 3);
        assert!(e.msg.contains("unterminated"), "{}", e.msg);
        let mut lx = Lexer::new("# ok\n#bad\u{0}");
        assert_eq!(lx.next_item().unwrap_err().line, 2);
    }

    #[test]
    fn command_splitting() {
        let w = split_command("xform -n 'a b' -t 1 \\\n2 3 \"c\\\"d\" e\\ f").unwrap();
        assert_eq!(
            w,
            ["xform", "-n", "a b", "-t", "1", "2", "3", "c\"d", "e f"]
        );
        for shellish in [
            "xform a.rad | xform -t 1 0 0",
            "cat $HOME/x",
            "ls *.rad",
            "a=1 b",
            "echo `x`",
            "echo 'open",
            "x > y",
            "~/a",
        ] {
            assert_eq!(split_command(shellish), None, "{shellish}");
        }
        assert_eq!(split_command("  ").unwrap(), Vec::<String>::new());
    }

    #[test]
    fn pipeline_splitting() {
        let p = split_pipeline("genbox m b 1 1 1 | xform -n 'x|y' -t 1 0 0|xform -rz 9").unwrap();
        assert_eq!(
            p,
            [
                vec!["genbox", "m", "b", "1", "1", "1"],
                vec!["xform", "-n", "x|y", "-t", "1", "0", "0"],
                vec!["xform", "-rz", "9"]
            ]
        );
        assert_eq!(split_pipeline("genbox m b 1 1 1").unwrap().len(), 1);
        for shellish in ["a || b", "a | ", "| a", "a | b > c", "a | $B"] {
            assert_eq!(split_pipeline(shellish), None, "{shellish}");
        }
    }
}
