//! A Wavefront MTL parser: the statements snell maps, with line numbers in errors.
//!
//! `tobj` parses MTL files too, but gives no line numbers, panics on a colour with
//! fewer than three numbers, and keeps texture options (`-bm`, `-o`, `-s`) inside the
//! file name. This parser reads `newmtl`, `Ka Kd Ks Ke Tf` (also `Kt`; one or three
//! numbers), `Ns Ni d Tr illum`, and `map_Kd map_Ks map_Ke bump map_Bump map_bump norm`
//! with their options; other statements are ignored. A malformed statement is a
//! warning naming its line, and is skipped: MTL files in the wild are sloppy, and the
//! rest of the material is still worth having.

use std::path::Path;

use crate::files;
use crate::scene::load::diag::{Warnings, decode_text, file_problem, latin1_warning, looks_like_text, sniff};

type Parsed<T> = std::result::Result<T, String>;

/// A texture statement: the file name and the options snell uses.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct TexSpec {
    /// The file name as written (relative to the .mtl).
    pub file: String,
    /// `-bm`: bump multiplier.
    pub bm: f32,
    /// `-o`: UV offset.
    pub offset: [f32; 2],
    /// `-s`: UV scale.
    pub scale: [f32; 2],
    /// `-clamp on`.
    pub clamp: bool,
}

/// One `newmtl` block.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct MtlMaterial {
    /// Name after `newmtl`.
    pub name: String,
    /// `Kd`.
    pub kd: Option<[f32; 3]>,
    /// `Ks`.
    pub ks: Option<[f32; 3]>,
    /// `Ke`.
    pub ke: Option<[f32; 3]>,
    /// `Tf` (or `Kt`).
    pub tf: Option<[f32; 3]>,
    /// `Ns`.
    pub ns: Option<f32>,
    /// `Ni`.
    pub ni: Option<f32>,
    /// `d` (dissolve, 1 = opaque).
    pub d: Option<f32>,
    /// `Tr` (transparency, 1 − d).
    pub tr: Option<f32>,
    /// `illum`.
    pub illum: Option<u32>,
    /// `map_Kd`.
    pub map_kd: Option<TexSpec>,
    /// `map_Ks`.
    pub map_ks: Option<TexSpec>,
    /// `map_Ke`.
    pub map_ke: Option<TexSpec>,
    /// `bump`, `map_Bump`, `map_bump`.
    pub bump: Option<TexSpec>,
    /// `norm`.
    pub norm: Option<TexSpec>,
}

/// Options with a fixed number of arguments; `-o -s -t` take one to three numbers.
const TEXTURE_OPTIONS: &[(&str, usize)] = &[
    ("-blendu", 1),
    ("-blendv", 1),
    ("-bm", 1),
    ("-boost", 1),
    ("-cc", 1),
    ("-clamp", 1),
    ("-colorspace", 1),
    ("-imfchan", 1),
    ("-mm", 2),
    ("-texres", 1),
    ("-type", 1),
];

fn number(key: &str, word: Option<&str>) -> Parsed<f32> {
    let word = word.ok_or_else(|| format!("{key}: a number is missing"))?;
    match word.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("{key}: '{word}' is not a number")),
    }
}

fn color(key: &str, words: &[&str]) -> Parsed<[f32; 3]> {
    match words {
        ["spectral" | "xyz", ..] => Err(format!("{key} {} colours are not supported", words[0])),
        [r] => Ok([number(key, Some(r))?; 3]),
        [r, g, b] => Ok([number(key, Some(r))?, number(key, Some(g))?, number(key, Some(b))?]),
        _ => Err(format!("{key} needs 1 or 3 numbers, found {}", words.len())),
    }
}

fn texture(key: &str, words: &[&str]) -> Parsed<TexSpec> {
    let mut spec = TexSpec { file: String::new(), bm: 1.0, offset: [0.0; 2], scale: [1.0; 2], clamp: false };
    let mut name: Vec<&str> = Vec::new();
    let mut i = 0;
    while i < words.len() {
        let w = words[i];
        if let Some(&(_, n)) = TEXTURE_OPTIONS.iter().find(|(o, _)| *o == w) {
            let args = words.get(i + 1..i + 1 + n).ok_or_else(|| format!("{key}: option {w} needs {n} argument(s)"))?;
            match w {
                "-bm" => spec.bm = number(key, Some(args[0]))?,
                "-clamp" => spec.clamp = args[0] == "on",
                _ => {}
            }
            i += 1 + n;
        } else if matches!(w, "-o" | "-s" | "-t") {
            let mut vals = Vec::new();
            while vals.len() < 3 {
                match words.get(i + 1 + vals.len()).and_then(|v| v.parse::<f32>().ok()) {
                    Some(v) => vals.push(v),
                    None => break,
                }
            }
            if vals.is_empty() {
                return Err(format!("{key}: option {w} needs numbers"));
            }
            let uv = [vals[0], *vals.get(1).unwrap_or(&if w == "-s" { vals[0] } else { 0.0 })];
            match w {
                "-o" => spec.offset = uv,
                "-s" => spec.scale = uv,
                _ => {}
            }
            i += 1 + vals.len();
        } else {
            name.push(w);
            i += 1;
        }
    }
    if name.is_empty() {
        return Err(format!("{key}: no file name"));
    }
    spec.file = name.join(" ");
    Ok(spec)
}

/// Reads and parses the MTL file `file`, which its OBJ names `name`. Only a regular
/// file is read; text that is not UTF-8 is read as Latin-1 ([`decode_text`]), with a
/// warning.
///
/// # Errors
/// Why the file cannot be used, as the OBJ's warning says it after `mtllib`:
/// `'name' not found`, `'name' is not a regular file (it is a FIFO)`,
/// `'name' is not an MTL file: it looks like a PNG image`...
pub(crate) fn load(file: &Path, name: &str, warnings: &mut Warnings) -> Parsed<Vec<MtlMaterial>> {
    let bytes = files::read(file).map_err(|e| file_problem(name, &e))?;
    if !looks_like_text(&bytes) {
        let what = sniff(&bytes).unwrap_or("binary data");
        return Err(format!("'{name}' is not an MTL file: it looks like {what}"));
    }
    let (text, latin1) = decode_text(&bytes);
    if let Some(line) = latin1 {
        warnings.add(file, latin1_warning(line));
    }
    Ok(parse(file, text.strip_prefix('\u{feff}').unwrap_or(&text), warnings))
}

/// Parses the MTL text of `path`; malformed statements become warnings.
pub(crate) fn parse(path: &Path, text: &str, warnings: &mut Warnings) -> Vec<MtlMaterial> {
    let mut out: Vec<MtlMaterial> = Vec::new();
    let mut orphan_warned = false;
    // Statements after a nameless newmtl belong to nothing.
    let mut skipping = false;
    for (n, raw) in text.lines().enumerate() {
        let line = n + 1;
        // Comments: a '#' at the start or after whitespace runs to the end of the line.
        let content = match raw.find('#') {
            Some(i) if i == 0 || raw[..i].ends_with(char::is_whitespace) => &raw[..i],
            _ => raw,
        };
        let words: Vec<&str> = content.split_whitespace().collect();
        let Some((&key, args)) = words.split_first() else { continue };
        if key == "newmtl" {
            let name = content.trim_start().strip_prefix("newmtl").unwrap_or("").trim();
            skipping = name.is_empty();
            if skipping {
                warnings.add(path, format!("line {line}: newmtl without a name; its statements are ignored"));
            } else {
                out.push(MtlMaterial { name: name.to_owned(), ..MtlMaterial::default() });
            }
            continue;
        }
        let Some(m) = out.last_mut().filter(|_| !skipping) else {
            if !orphan_warned && !skipping {
                warnings.add(path, format!("line {line}: '{key}' before any newmtl; ignored"));
                orphan_warned = true;
            }
            continue;
        };
        if let Err(message) = statement(m, key, args) {
            warnings.add(path, format!("line {line}: {message}; statement ignored"));
        }
    }
    out
}

/// Applies one statement to `m`.
fn statement(m: &mut MtlMaterial, key: &str, args: &[&str]) -> Parsed<()> {
    match key {
        "Kd" => m.kd = Some(color(key, args)?),
        "Ks" => m.ks = Some(color(key, args)?),
        "Ke" => m.ke = Some(color(key, args)?),
        "Tf" | "Kt" => m.tf = Some(color(key, args)?),
        "Ns" => m.ns = Some(number(key, args.first().copied())?),
        "Ni" => m.ni = Some(number(key, args.first().copied())?),
        "d" => m.d = Some(number(key, args.iter().copied().find(|w| *w != "-halo"))?),
        "Tr" => m.tr = Some(number(key, args.first().copied())?),
        "illum" => {
            let v = args.first().and_then(|w| w.parse::<u32>().ok());
            m.illum = Some(v.ok_or("illum needs a whole number")?);
        }
        "map_Kd" => m.map_kd = Some(texture(key, args)?),
        "map_Ks" => m.map_ks = Some(texture(key, args)?),
        "map_Ke" => m.map_ke = Some(texture(key, args)?),
        "bump" | "map_Bump" | "map_bump" => m.bump = Some(texture(key, args)?),
        "norm" | "map_Kn" => m.norm = Some(texture(key, args)?),
        _ => {} // Ka, map_Ka, map_Ns, map_d, disp, refl, PBR extensions...: not used
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_ok(text: &str) -> Vec<MtlMaterial> {
        let mut w = Warnings::default();
        let m = parse(Path::new("t.mtl"), text, &mut w);
        assert_eq!(w.into_lines(), Vec::<String>::new());
        m
    }

    fn parse_warn(text: &str) -> String {
        let mut w = Warnings::default();
        parse(Path::new("t.mtl"), text, &mut w);
        w.into_lines().join("\n")
    }

    #[test]
    fn reads_colours_options_and_comments() {
        let m = parse_ok(
            "# c\nnewmtl glass \n Kd 0.5 # grey\n Tf 1 0.5 0\n Ni 1.5\n illum 7\n\
             map_bump -imfchan r bumpmap2.jpg -bm 1.5\n map_Kd -o 0.1 -s 2 3 my tex.png\nnewmtl b\nd -halo 0.25\n",
        );
        assert_eq!(m.len(), 2);
        assert_eq!(m[0].name, "glass");
        assert_eq!(m[0].kd, Some([0.5; 3]));
        assert_eq!(m[0].tf, Some([1.0, 0.5, 0.0]));
        assert_eq!((m[0].ni, m[0].illum), (Some(1.5), Some(7)));
        let bump = m[0].bump.as_ref().unwrap();
        assert_eq!((bump.file.as_str(), bump.bm), ("bumpmap2.jpg", 1.5));
        let kd = m[0].map_kd.as_ref().unwrap();
        assert_eq!((kd.file.as_str(), kd.offset, kd.scale), ("my tex.png", [0.1, 0.0], [2.0, 3.0]));
        assert_eq!(m[1].d, Some(0.25));
    }

    #[test]
    fn bad_statements_are_warnings_naming_the_line() {
        assert_eq!(
            parse_warn("newmtl a\nKd 1 1\n"),
            "t.mtl: line 2: Kd needs 1 or 3 numbers, found 2; statement ignored"
        );
        assert_eq!(
            parse_warn("newmtl a\n\nNs shiny\n"),
            "t.mtl: line 3: Ns: 'shiny' is not a number; statement ignored"
        );
        assert_eq!(parse_warn("newmtl\nKd 1\n"), "t.mtl: line 1: newmtl without a name; its statements are ignored");
        assert_eq!(parse_warn("newmtl a\nillum x\n"), "t.mtl: line 2: illum needs a whole number; statement ignored");
        assert_eq!(
            parse_warn("newmtl a\nmap_Kd -bm\n"),
            "t.mtl: line 2: map_Kd: option -bm needs 1 argument(s); statement ignored"
        );
        let m = parse(Path::new("t.mtl"), "newmtl a\nKd 1 1\nNs 5\n", &mut Warnings::default());
        assert_eq!((m[0].kd, m[0].ns), (None, Some(5.0)), "the rest of the material is kept");
    }
}
