//! Lists of servo IDs as people write them: `1-18`, `1,3,5-7`.

use super::protocol::MAX_ID;

/// The IDs of `text` (comma-separated IDs and inclusive ranges), in the order given, each once;
/// an error names the piece that is not an ID (0-253) or a range of them.
pub fn parse_ids(text: &str) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let id = |s: &str| {
        s.trim()
            .parse::<u8>()
            .ok()
            .filter(|&v| v <= MAX_ID)
            .ok_or_else(|| format!("`{}` is not a servo ID (0-253)", s.trim()))
    };
    for piece in text.split(',').filter(|p| !p.trim().is_empty()) {
        let (lo, hi) = match piece.split_once('-') {
            Some((a, b)) => (id(a)?, id(b)?),
            None => {
                let v = id(piece)?;
                (v, v)
            }
        };
        if lo > hi {
            return Err(format!("`{}`: the range runs backwards", piece.trim()));
        }
        for v in lo..=hi {
            if !out.contains(&v) {
                out.push(v);
            }
        }
    }
    if out.is_empty() {
        return Err(format!("`{text}` names no servo ID"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_and_ranges_parse_and_bad_ones_are_named() {
        assert_eq!(parse_ids("1-18").unwrap(), (1..=18).collect::<Vec<u8>>());
        assert_eq!(parse_ids("3, 1,5-6,3").unwrap(), [3, 1, 5, 6]);
        assert!(parse_ids("254").unwrap_err().contains("254"));
        assert!(parse_ids("1-x").unwrap_err().contains("`x`"));
        assert!(parse_ids("9-2").unwrap_err().contains("backwards"));
        assert!(parse_ids(" , ").is_err());
    }
}
