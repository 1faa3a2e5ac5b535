//! Face indices checked before `tobj` reads them: `tobj` trusts them in its
//! arithmetic (`2·vt + 1`, `count + i` for relative indices, `i − 1`), which overflows
//! for huge values (a panic with debug assertions, a silently wrong index without) and
//! turns index 0 into "no index". Every index of every `f` statement must be a
//! non-zero integer naming an element that exists: positive indices count from the
//! start of the file (forward references are allowed, as `tobj` allows them), negative
//! ones back from the elements defined before the face. As in `tobj`, the indices of a
//! kind the file has none of (normals, say) are ignored, and a malformed `v`, `vt` or
//! `vn` line before the face is left for `tobj` to report, so that the first problem in
//! the file is the one named.

/// What an index of a face vertex refers to, in `v/vt/vn` order.
const KINDS: [(&str, &str); 3] = [("v", "vertex"), ("vt", "texture coordinate"), ("vn", "normal")];

/// The first face index that does not name an element, as (1-based line, message).
pub(crate) fn check_face_indices(text: &str) -> Result<(), (usize, String)> {
    let mut total = [0usize; 3];
    for line in text.lines() {
        if let Some(k) = element_kind(line) {
            total[k] += 1;
        }
    }
    let mut so_far = [0usize; 3];
    for (n, line) in text.lines().enumerate() {
        if let Some(k) = element_kind(line) {
            if !well_formed(k, line) {
                return Ok(()); // tobj stops here, before any face after it
            }
            so_far[k] += 1;
            continue;
        }
        let mut words = line.split_whitespace();
        if words.next() != Some("f") {
            continue;
        }
        for (corner, word) in words.enumerate() {
            for (k, part) in word.split('/').enumerate().take(3) {
                if part.is_empty() {
                    continue;
                }
                // Unparsable numbers are tobj's to report (a bad face).
                let Ok(i) = part.parse::<i64>() else { continue };
                if total[k] == 0 {
                    continue;
                }
                let (name, what) = KINDS[k];
                let ok = match i {
                    0 => false,
                    i if i > 0 => i.unsigned_abs() <= total[k] as u64,
                    i => i.unsigned_abs() <= so_far[k] as u64,
                };
                if !ok {
                    let have = if i < 0 {
                        format!("{} {name} before it", so_far[k])
                    } else {
                        format!("{} {name} in the file", total[k])
                    };
                    let why = if i == 0 { " (OBJ indices start at 1)".to_string() } else { format!(" ({have})") };
                    return Err((n + 1, format!("face corner {}: {what} index {i} does not exist{why}", corner + 1)));
                }
            }
        }
    }
    Ok(())
}

/// True when `tobj` reads the `v`, `vt` or `vn` statement `line` (kind `k`): its first 3,
/// 2 or 3 words after the keyword are numbers.
fn well_formed(k: usize, line: &str) -> bool {
    let n = [3, 2, 3][k];
    let words: Vec<&str> = line.split_whitespace().skip(1).take(n).collect();
    words.len() == n && words.iter().all(|w| w.parse::<f32>().is_ok())
}

/// 0, 1 or 2 for a `v`, `vt` or `vn` statement.
fn element_kind(line: &str) -> Option<usize> {
    let word = line.split_whitespace().next()?;
    KINDS.iter().position(|(name, _)| *name == word)
}

#[cfg(test)]
mod tests {
    use super::*;

    const QUAD: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 1\nvn 0 0 1\n";

    #[test]
    fn indices_that_exist_pass() {
        assert_eq!(check_face_indices(&format!("{QUAD}f 1/1/1 2/2/1 3/1/1 4\nf -4 -3//-1 -2/-1\n")), Ok(()));
        // A forward reference, as tobj accepts it.
        assert_eq!(check_face_indices("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"), Ok(()));
        // Unparsable words are left to tobj.
        assert_eq!(check_face_indices(&format!("{QUAD}f 1 x 3\n")), Ok(()));
        // Normals named by a file that has none are ignored, as tobj ignores them.
        assert_eq!(check_face_indices("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//7 2//8 3//9\n"), Ok(()));
        // A malformed vertex before the face is tobj's error to report, not the index.
        assert_eq!(check_face_indices("v 0 0 0\nv 1 0\nf 1 2 3\n"), Ok(()));
    }

    #[test]
    fn indices_that_do_not_exist_are_named() {
        let huge = format!("{QUAD}f 1/9223372036854775807 2 3\n");
        assert_eq!(
            check_face_indices(&huge),
            Err((
                8,
                "face corner 1: texture coordinate index 9223372036854775807 does not exist (2 vt in the file)".into()
            ))
        );
        assert_eq!(
            check_face_indices(&format!("{QUAD}f 1 2 0\n")),
            Err((8, "face corner 3: vertex index 0 does not exist (OBJ indices start at 1)".into()))
        );
        assert_eq!(
            check_face_indices(&format!("{QUAD}f 1//-2 2 3\n")),
            Err((8, "face corner 1: normal index -2 does not exist (1 vn before it)".into()))
        );
        assert_eq!(
            check_face_indices(&format!("{QUAD}f -9223372036854775808 2 3\n")),
            Err((8, "face corner 1: vertex index -9223372036854775808 does not exist (4 v before it)".into()))
        );
        assert_eq!(check_face_indices("v 0 0 0\nf 1 2 3\n").unwrap_err().0, 2);
    }
}
