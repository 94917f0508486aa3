//! docs/scene_reference.md is generated from the scene, mill and table-sweep definitions
//! themselves (their serde structs: field names, types, defaults and doc comments), so it
//! cannot drift from the code: this test regenerates it and fails when the committed file
//! differs. `UPDATE_DOCS=1 cargo test --release --test docs_reference` rewrites it.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

/// One key of a struct read from a TOML file.
struct Field {
    name: String,
    ty: String,
    optional: bool,
    doc: String,
}

/// The `Deserialize` structs of a source file, by name, with their doc comment and fields.
fn structs(src: &str) -> BTreeMap<String, (String, Vec<Field>)> {
    let lines: Vec<&str> = src.lines().collect();
    let mut out = BTreeMap::new();
    let mut i = 0;
    while i < lines.len() {
        let l = lines[i].trim_start();
        let Some(rest) = l.strip_prefix("pub struct ") else {
            i += 1;
            continue;
        };
        let name = rest.split(|c: char| !c.is_alphanumeric()).next().unwrap();
        // The attributes and doc comment above it.
        let mut j = i;
        let mut derive = false;
        let mut doc = Vec::new();
        while j > 0 {
            let a = lines[j - 1].trim_start();
            if let Some(d) = a.strip_prefix("///") {
                doc.push(d.trim().to_string());
            } else if a.starts_with("#[") {
                derive |= a.contains("Deserialize");
            } else {
                break;
            }
            j -= 1;
        }
        doc.reverse();
        if !derive || !l.ends_with('{') {
            i += 1;
            continue;
        }
        let mut fields = Vec::new();
        let (mut fdoc, mut default, mut skip) = (Vec::new(), false, false);
        i += 1;
        while i < lines.len() && lines[i].trim_start() != "}" && !lines[i].starts_with('}') {
            let f = lines[i].trim();
            if let Some(d) = f.strip_prefix("///") {
                fdoc.push(d.trim().to_string());
            } else if f.starts_with("#[serde(") {
                default |= f.contains("default");
                skip |= f.contains("skip");
            } else if let Some(decl) = f.strip_prefix("pub ") {
                if let Some((n, t)) = decl.split_once(':') {
                    if !skip {
                        let ty = t.trim().trim_end_matches(',').to_string();
                        fields.push(Field {
                            name: n.trim().to_string(),
                            optional: default || ty.starts_with("Option<"),
                            ty,
                            doc: fdoc.join(" "),
                        });
                    }
                }
                fdoc.clear();
                default = false;
                skip = false;
            }
            i += 1;
        }
        out.insert(name.to_string(), (doc.join(" "), fields));
    }
    out
}

/// The units of the scene's quantity types (`unit!(MPerS, "m/s")`).
fn units(src: &str) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for chunk in src.split("unit!(").skip(1) {
        let body = &chunk[..chunk.find(");").unwrap_or(chunk.len())];
        let body: String = body
            .lines()
            .filter(|l| !l.trim_start().starts_with("///"))
            .collect::<Vec<_>>()
            .join(" ");
        let mut parts = body.split(',').map(str::trim);
        if let (Some(t), Some(u)) = (parts.next(), parts.next()) {
            if t.chars().all(|c| c.is_alphanumeric()) && u.starts_with('"') {
                out.insert(t.to_string(), u.trim_matches('"').to_string());
            }
        }
    }
    out
}

/// The struct a field's type holds, if it is one of `known`.
fn nested<'a>(ty: &str, known: &'a BTreeMap<String, (String, Vec<Field>)>) -> Option<&'a str> {
    ty.split(|c: char| !c.is_alphanumeric() && c != '_')
        .find_map(|w| known.get_key_value(w).map(|(k, _)| k.as_str()))
}

/// The `Deserialize` enums of a source file with their variants as a file spells them
/// (snake_case, as their `rename_all` says).
fn enums(src: &str) -> BTreeMap<String, Vec<String>> {
    let mut out = BTreeMap::new();
    let lines: Vec<&str> = src.lines().collect();
    for (i, l) in lines.iter().enumerate() {
        let Some(rest) = l.trim_start().strip_prefix("pub enum ") else {
            continue;
        };
        let attrs = lines[i.saturating_sub(4)..i].join(" ");
        if !attrs.contains("Deserialize") || !attrs.contains("snake_case") {
            continue;
        }
        let name = rest.split(|c: char| !c.is_alphanumeric()).next().unwrap();
        let mut variants = Vec::new();
        for v in &lines[i + 1..] {
            let v = v.trim();
            if v.starts_with('}') {
                break;
            }
            if v.starts_with("//") || v.starts_with('#') || v.is_empty() {
                continue;
            }
            let id: String = v.chars().take_while(|c| c.is_alphanumeric()).collect();
            let mut snake = String::new();
            for (k, c) in id.chars().enumerate() {
                if c.is_uppercase() && k > 0 {
                    snake.push('_');
                }
                snake.push(c.to_ascii_lowercase());
            }
            variants.push(format!("\"{snake}\""));
        }
        out.insert(name.to_string(), variants);
    }
    out
}

/// `T` of `Wrapper<T>`, or the type itself.
fn unwrap_type<'a>(ty: &'a str, wrapper: &str) -> &'a str {
    ty.strip_prefix(wrapper)
        .and_then(|t| t.strip_suffix('>'))
        .unwrap_or(ty)
}

/// The type as a reader of the file sees it.
fn shown_type(
    ty: &str,
    units: &BTreeMap<String, String>,
    enums: &BTreeMap<String, Vec<String>>,
) -> String {
    let inner = unwrap_type(unwrap_type(ty, "Option<"), "Spanned<").to_string();
    if let Some(v) = enums.get(&inner) {
        return v.join(" or ");
    }
    if let Some(u) = inner
        .strip_prefix("Q<")
        .and_then(|u| units.get(u.trim_end_matches('>')))
    {
        return if u == "1" {
            "number (dimensionless)".into()
        } else {
            format!("number or \"N {u}\"")
        };
    }
    match inner.as_str() {
        "f64" => "number".into(),
        "u64" | "usize" | "u32" => "integer".into(),
        "bool" => "boolean".into(),
        "String" => "string".into(),
        "PathBuf" => "path (relative to the file)".into(),
        "[f64; 3]" => "[x, y, z]".into(),
        "Vec<f64>" => "list of numbers".into(),
        // src/tables/config.rs: an explicit list or a range.
        "AxisSpec" => "list of numbers, or { from, to, count, log }".into(),
        other => format!("`{other}`"),
    }
}

struct Defs<'a> {
    known: &'a BTreeMap<String, (String, Vec<Field>)>,
    units: &'a BTreeMap<String, String>,
    enums: &'a BTreeMap<String, Vec<String>>,
}

fn section(out: &mut String, path: &str, name: &str, defs: &Defs) {
    let known = defs.known;
    let (doc, fields) = &known[name];
    if path.is_empty() {
        let _ = writeln!(out, "\n### Top-level keys\n");
    } else {
        let _ = writeln!(out, "\n### `[{path}]`\n");
    }
    if !doc.is_empty() {
        let _ = writeln!(out, "{doc}\n");
    }
    let _ = writeln!(
        out,
        "| key | value | required | meaning |\n|---|---|---|---|"
    );
    let mut subs = Vec::new();
    for f in fields {
        let sub = nested(&f.ty, known).filter(|s| *s != name);
        let child = if path.is_empty() {
            f.name.clone()
        } else {
            format!("{path}.{}", f.name)
        };
        let value = match sub {
            Some(_) => format!("table `[{child}]`, below"),
            None => shown_type(&f.ty, defs.units, defs.enums),
        };
        let _ = writeln!(
            out,
            "| `{}` | {} | {} | {} |",
            f.name,
            value.replace('|', "\\|"),
            if f.optional { "no" } else { "yes" },
            f.doc.replace('|', "\\|")
        );
        if let Some(s) = sub {
            subs.push((child, s));
        }
    }
    for (p, s) in subs {
        section(out, &p, s, defs);
    }
}

fn generate(root: &Path) -> String {
    let read = |p: &str| std::fs::read_to_string(root.join(p)).unwrap();
    let scene_src = read("src/pipeline/scene.rs");
    let mill_src =
        read("src/mill/scene.rs") + &read("src/mill/geometry.rs") + &read("src/dem/rheology.rs");
    let tables_src = read("src/tables/config.rs");
    let units = units(&scene_src);
    let mut out = String::from(
        "# Scene, mill and table-sweep files: every key\n\n\
         Generated from the definitions in `src/pipeline/scene.rs`, `src/mill/scene.rs`,\n\
         `src/mill/geometry.rs`, `src/dem/rheology.rs` and `src/tables/config.rs` (their fields,\n\
         types and doc comments) by\n\
         `tests/docs_reference.rs`, which fails when this file and the code differ; regenerate with\n\
         `UPDATE_DOCS=1 cargo test --release --test docs_reference`. An unknown key is refused\n\
         (exit status 2, naming the file, the line and the key). \"number or \\\"N unit\\\"\" takes a\n\
         number in the key's unit or a string with exactly that unit.\n",
    );
    for (title, src, root_struct, what) in [
        (
            "Scene files (`comminute run SCENE.toml`)",
            &scene_src,
            "SceneFile",
            "data/scenes/default.toml",
        ),
        (
            "Mill files (`comminute mill MILL.toml`, or `[mill.scene]` of a scene)",
            &mill_src,
            "MillScene",
            "data/scenes/default_mill.toml",
        ),
        (
            "Table sweeps (`comminute tables build CONFIG.toml`)",
            &tables_src,
            "SweepConfig",
            "data/tables/default.toml",
        ),
    ] {
        let known = structs(src);
        assert!(known.contains_key(root_struct), "{root_struct} not found");
        let enums = enums(src);
        let _ = writeln!(out, "\n## {title}\n\nExample: `{what}`.");
        let defs = Defs {
            known: &known,
            units: &units,
            enums: &enums,
        };
        section(&mut out, "", root_struct, &defs);
    }
    out
}

#[test]
fn scene_reference_matches_the_code() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let doc = root.join("docs/scene_reference.md");
    let text = generate(root);
    // Every key of the shipped default scene is documented.
    for key in [
        "tables",
        "bond_strength_pa",
        "x50_um",
        "time_s",
        "tip_speed_m_s",
        "viscosity_pa_s",
    ] {
        assert!(text.contains(&format!("| `{key}` |")), "{key} missing");
    }
    if std::env::var("UPDATE_DOCS").as_deref() == Ok("1") {
        std::fs::write(&doc, &text).unwrap();
        return;
    }
    let committed = std::fs::read_to_string(&doc).unwrap_or_default();
    assert!(
        committed == text,
        "docs/scene_reference.md differs from the code's definitions; regenerate it with \
         UPDATE_DOCS=1 cargo test --release --test docs_reference"
    );
}
