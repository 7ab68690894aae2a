//! Reading JSON Lines streams back.

use std::path::Path;

use serde::de::DeserializeOwned;

use crate::error::RecordError;

/// The newline-terminated lines of `text`, numbered from 1, without their
/// `\n` (or `\r\n`). An unterminated final line is left out: every record
/// this crate writes ends with a newline, so such a line is a write torn by
/// a kill.
pub(crate) fn complete_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let complete = match text.rfind('\n') {
        Some(end) => &text[..=end],
        None => "",
    };
    complete.lines().enumerate().map(|(i, line)| (i + 1, line))
}

/// Reads a JSON Lines file: one `T` per line. Blank lines are skipped and an
/// unterminated final line (a write torn by a kill) is ignored; any other
/// line that does not parse as `T` is an error naming the file and line.
pub fn read_jsonl<T: DeserializeOwned>(path: impl AsRef<Path>) -> Result<Vec<T>, RecordError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(RecordError::io(path))?;
    complete_lines(&text)
        .filter(|(_, line)| !line.trim().is_empty())
        .map(|(line, text)| {
            serde_json::from_str(text).map_err(|source| RecordError::Json {
                path: path.to_path_buf(),
                line: Some(line),
                source,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn complete_lines_drop_the_torn_tail() {
        let lines: Vec<_> = complete_lines("a\nb\r\nc").collect();
        assert_eq!(lines, vec![(1, "a"), (2, "b")]);
        assert_eq!(complete_lines("abc").count(), 0);
        assert_eq!(complete_lines("").count(), 0);
        assert_eq!(complete_lines("a\n").count(), 1);
    }
}
