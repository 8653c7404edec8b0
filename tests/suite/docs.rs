//! Numbers quoted in README.md and docs/ come from generated blocks: each
//! block names, in one short comment, its template under docs/templates/;
//! the template's first line names the committed result files its numbers
//! come from (docs/results/, written by `scripts/refresh-docs.sh` from the
//! command each file names), and the block's text must be the template
//! filled from them. A number edited by hand fails here;
//! `SKYSAIL_REFRESH_DOCS=1` rewrites the blocks instead (what the script
//! does after re-running the commands). The documents themselves read as
//! prose: no line of README.md or docs/*.md is longer than `WIDTH`.

use serde_json::Value;
use std::path::{Path, PathBuf};

const OPEN: &str = "<!-- generated from ";
const CLOSE: &str = "<!-- end generated -->";
/// The first line of a template file: `results: <file> <file> ...`.
const RESULTS: &str = "results:";
/// The longest line a document may hold, in characters.
const WIDTH: usize = 160;

/// One block: where it is, its template file, and its text.
struct Block {
    file: PathBuf,
    line: usize,
    /// The template file, relative to the repository root.
    template_file: String,
    /// Byte range of the text between the comment and the closing marker.
    text: std::ops::Range<usize>,
}

/// A template: the result files it is filled from and its text.
struct Template {
    /// One file, whose result the template's paths start from, or several,
    /// whose results the paths reach by file stem first
    /// (`{{tethered-modes-sail.success.p}}`).
    results: Vec<String>,
    text: String,
}

fn blocks(file: &Path, doc: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut at = 0;
    while let Some(i) = doc[at..].find(OPEN).map(|i| i + at) {
        let line = doc[..i].lines().count() + 1;
        let head_end = doc[i..].find(" -->\n").map(|j| i + j).unwrap_or_else(|| {
            panic!(
                "{}:{line}: a block's comment is `{OPEN}<template> -->` on one line",
                file.display()
            )
        });
        let template_file = doc[i + OPEN.len()..head_end].trim().to_string();
        assert!(
            !template_file.is_empty() && !template_file.contains(char::is_whitespace),
            "{}:{line}: a block names one template file",
            file.display()
        );
        let start = head_end + 5;
        let end = doc[start..]
            .find(CLOSE)
            .map(|j| start + j)
            .unwrap_or_else(|| panic!("{}:{line}: no `{CLOSE}`", file.display()));
        out.push(Block {
            file: file.to_path_buf(),
            line,
            template_file,
            text: start..end,
        });
        at = end + CLOSE.len();
    }
    out
}

/// A template file's parts: its `results:` line, then its text.
fn template(name: &str, file: &str) -> Result<Template, String> {
    let (head, text) = file
        .split_once('\n')
        .ok_or_else(|| format!("{name}: no `{RESULTS}` line"))?;
    let results: Vec<String> = head
        .strip_prefix(RESULTS)
        .ok_or_else(|| format!("{name}: the first line is `{RESULTS} <result files>`"))?
        .split_whitespace()
        .map(str::to_string)
        .collect();
    if results.is_empty() {
        return Err(format!("{name}: `{RESULTS}` names no result file"));
    }
    Ok(Template {
        results,
        text: text.to_string(),
    })
}

fn read_template(name: &str) -> Template {
    let p = crate::root().join(name);
    let file = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    template(name, &file).unwrap_or_else(|e| panic!("{e}"))
}

/// The value at `path` in `v`: keys and array indices separated by dots;
/// `name[key=value]` picks the element of array `name` whose `key` is
/// `value` (which may hold dots and `=`).
fn lookup<'a>(v: &'a Value, path: &str) -> Result<&'a Value, String> {
    let mut segments = Vec::new();
    let (mut depth, mut start) = (0, 0);
    for (i, c) in path.char_indices() {
        match c {
            '[' => depth += 1,
            ']' => depth -= 1,
            '.' if depth == 0 => {
                segments.push(&path[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    segments.push(&path[start..]);
    let mut cur = v;
    for seg in segments {
        let (name, pick) = match seg.find('[') {
            Some(i) => (&seg[..i], Some(seg[i + 1..].trim_end_matches(']'))),
            None => (seg, None),
        };
        if !name.is_empty() {
            cur = match name.parse::<usize>() {
                Ok(i) => cur.get(i),
                Err(_) => cur.get(name),
            }
            .ok_or_else(|| format!("no `{name}` at `{path}`"))?;
        }
        if let Some(pick) = pick {
            let (k, want) = pick
                .split_once('=')
                .ok_or_else(|| format!("`[{pick}]` is not key=value"))?;
            cur = cur
                .as_array()
                .and_then(|a| {
                    a.iter().find(|e| match &e[k] {
                        Value::String(s) => s == want,
                        // A number or a bool, as JSON writes it.
                        other => format!("{other}") == want,
                    })
                })
                .ok_or_else(|| format!("no element with {k} = {want} at `{path}`"))?;
        }
    }
    Ok(cur)
}

/// `x` formatted by `spec`: flags `-` (negated), `k` (thousandths), `M`
/// (millionths),
/// `%` (hundredfold), `,` (thousands separated), `+` (a sign on positive
/// values too), then `.N` digits.
fn format(x: f64, spec: &str) -> String {
    let (flags, digits) = match spec.rfind('.') {
        Some(i) => (&spec[..i], spec[i + 1..].parse::<usize>().unwrap_or(0)),
        None => (spec, 0),
    };
    let mut x = x;
    if flags.contains('-') {
        x = -x;
    }
    if flags.contains('k') {
        x *= 1e-3;
    }
    if flags.contains('M') {
        x *= 1e-6;
    }
    if flags.contains('%') {
        x *= 100.0;
    }
    let s = format!("{x:.digits$}");
    // "-0.0" reads as a sign that is not there.
    let s = if s
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    };
    let s = if flags.contains('+')
        && !s.starts_with('-')
        && s.chars().any(|c| ('1'..='9').contains(&c))
    {
        format!("+{s}")
    } else {
        s
    };
    if !flags.contains(',') {
        return s;
    }
    let (int, frac) = s
        .split_once('.')
        .map_or((s.as_str(), None), |(a, b)| (a, Some(b)));
    let (sign, int) = int.strip_prefix('-').map_or(("", int), |r| ("-", r));
    let mut grouped = String::new();
    for (i, c) in int.chars().enumerate() {
        if i > 0 && (int.len() - i) % 3 == 0 {
            grouped.push(',');
        }
        grouped.push(c);
    }
    match frac {
        Some(f) => format!("{sign}{grouped}.{f}"),
        None => format!("{sign}{grouped}"),
    }
}

/// Where `{{path|wrap}}` breaks a string: at spaces, before this column.
const WRAP: usize = 76;

/// `s` laid out from the end of `before`, broken at spaces so that no line
/// passes `WRAP` characters (a word longer than that stands alone), each
/// new line indented as the line `s` starts on.
fn wrapped(before: &str, s: &str) -> String {
    let line = before.rsplit('\n').next().unwrap_or("");
    let indent: String = line.chars().take_while(|c| *c == ' ').collect();
    let mut column = line.chars().count();
    let mut out = String::new();
    for (i, word) in s.split(' ').enumerate() {
        let n = word.chars().count();
        if i > 0 {
            if column + 1 + n > WRAP && column > indent.len() {
                out.push('\n');
                out += &indent;
                column = indent.len();
            } else {
                out.push(' ');
                column += 1;
            }
        }
        out += word;
        column += n;
    }
    out
}

/// The template filled from `result`: `{{path}}` or `{{path|spec}}`, where
/// a number's spec is `format`'s and a string's is empty or `wrap`.
fn render(template: &str, result: &Value) -> Result<String, String> {
    let mut out = String::new();
    let mut rest = template;
    while let Some(i) = rest.find("{{") {
        out += &rest[..i];
        let j = rest[i..].find("}}").ok_or("an unclosed `{{`")? + i;
        let inner = &rest[i + 2..j];
        let (path, spec) = inner.split_once('|').unwrap_or((inner, ""));
        let v = lookup(result, path.trim())?;
        out += &match v {
            Value::Number(n) => format(n.as_f64().unwrap_or(f64::NAN), spec.trim()),
            Value::String(s) if spec.trim() == "wrap" => wrapped(&out, s),
            Value::String(s) => s.clone(),
            other => other.to_string(),
        };
        rest = &rest[j + 2..];
    }
    Ok(out + rest)
}

/// Every template file under docs/templates/, relative to the root.
fn templates() -> Vec<String> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|e| e == "md") {
                out.push(p);
            }
        }
    }
    let root = crate::root();
    let mut v = Vec::new();
    walk(&root.join("docs/templates"), &mut v);
    let mut v: Vec<String> = v
        .iter()
        .map(|p| {
            p.strip_prefix(&root)
                .unwrap()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    v.sort();
    v
}

/// README.md and every Markdown file of docs/.
fn documents() -> Vec<PathBuf> {
    let root = crate::root();
    let mut v = vec![root.join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    v.extend(docs);
    v
}

fn load(result: &str) -> Value {
    let p = crate::root().join(result);
    let v: Value = serde_json::from_str(
        &std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display())),
    )
    .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    assert!(
        v["command"]
            .as_str()
            .is_some_and(|c| c.starts_with("skysail ")),
        "{}: a result names the skysail command that wrote it",
        p.display()
    );
    v
}

/// What a block's template is filled from: its one file's result, or the
/// results of its several files by file stem.
fn results(files: &[String]) -> Value {
    if let [one] = files {
        return load(one)["result"].clone();
    }
    let mut all = serde_json::Map::new();
    for f in files {
        let stem = Path::new(f)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or(f)
            .to_string();
        assert!(
            all.insert(stem.clone(), load(f)["result"].clone())
                .is_none(),
            "{f}: two of a block's results are named {stem}"
        );
    }
    Value::Object(all)
}

#[test]
fn every_generated_block_is_its_template_filled_from_its_committed_result() {
    let refresh = std::env::var_os("SKYSAIL_REFRESH_DOCS").is_some();
    let mut wrong = Vec::new();
    let mut count = 0;
    let mut used = std::collections::BTreeSet::new();
    for file in documents() {
        let doc = std::fs::read_to_string(&file).unwrap();
        let mut new = doc.clone();
        // Back to front, so that earlier ranges stay valid as text changes.
        for b in blocks(&file, &doc).into_iter().rev() {
            count += 1;
            assert!(
                used.insert(b.template_file.clone()),
                "{}:{}: {} fills a second block",
                b.file.display(),
                b.line,
                b.template_file
            );
            let t = read_template(&b.template_file);
            let v = results(&t.results);
            let want = render(&t.text, &v)
                .unwrap_or_else(|e| panic!("{}:{}: {e}", b.file.display(), b.line));
            if doc[b.text.clone()] != want {
                // The first line that differs, and the file line it is on.
                let (k, (written, wanted)) = doc[b.text.clone()]
                    .lines()
                    .chain(std::iter::repeat(""))
                    .zip(want.lines().chain(std::iter::repeat("")))
                    .take(
                        want.lines()
                            .count()
                            .max(doc[b.text.clone()].lines().count())
                            + 1,
                    )
                    .enumerate()
                    .find(|(_, (a, b))| a != b)
                    .unwrap_or((0, ("", "")));
                let at = doc[..b.text.start].lines().count() + 1 + k;
                wrong.push(format!(
                    "{}:{at}: the text is not what {} gives:\n  written: {written}\n  result:  {wanted}",
                    b.file.display(),
                    t.results.join(" and "),
                ));
                new.replace_range(b.text.clone(), &want);
            }
        }
        if refresh && new != doc {
            std::fs::write(&file, new).unwrap();
        }
    }
    assert!(count >= 5, "only {count} generated blocks");
    let unused: Vec<String> = templates()
        .into_iter()
        .filter(|t| !used.contains(t))
        .collect();
    assert!(unused.is_empty(), "templates no document fills: {unused:?}");
    assert!(
        refresh || wrong.is_empty(),
        "{}\n(scripts/refresh-docs.sh re-runs the commands; SKYSAIL_REFRESH_DOCS=1 cargo test --release docs:: rewrites the text from the committed results)",
        wrong.join("\n")
    );
}

#[test]
fn a_number_edited_by_hand_fails_the_check() {
    let result: Value =
        serde_json::json!({"a": {"energy_j": 15800.0, "rows": [{"name": "x=1.5", "p": 0.613}]}});
    let file = "results: test.json\nB uses {{a.energy_j|k.1}} kJ; {{a.rows[name=x=1.5].p|%.0}} % of {{a.energy_j|,.0}}\n";
    let t = template("t/x.md", file).unwrap();
    assert_eq!(t.results, ["test.json"]);
    let two = template(
        "t/y.md",
        &file.replace("test.json", "docs/results/a.json docs/results/b.json"),
    )
    .unwrap();
    assert_eq!(two.results, ["docs/results/a.json", "docs/results/b.json"]);
    assert!(template("t/z.md", "B uses {{a.energy_j}}\n").is_err());
    assert!(template("t/z.md", "results:\nB\n").is_err());
    let doc = format!("intro\n{OPEN}t/x.md -->\nB uses 15.8 kJ; 61 % of 15,800\n{CLOSE}\n");
    let b = &blocks(Path::new("t.md"), &doc)[0];
    assert_eq!(b.line, 2);
    assert_eq!(b.template_file, "t/x.md");
    let want = render(&t.text, &result).unwrap();
    assert_eq!(doc[b.text.clone()], want);
    let edited = doc.replace("15.8 kJ", "15.9 kJ");
    let b = &blocks(Path::new("t.md"), &edited)[0];
    assert_ne!(edited[b.text.clone()], want);
    assert_eq!(format(-0.04, ".1"), "0.0");
    assert_eq!(format(-31_500.0, "-k.1"), "31.5");
    assert_eq!(format(0.561, "+.2"), "+0.56");
    assert_eq!(format(1234.5, ",.1"), "1,234.5");
    assert_eq!(format(8_737_768.5, "M.1"), "8.7");
    assert!(render("{{a.missing}}", &result).is_err());
    let long = serde_json::json!({"v": "one two three ".repeat(20).trim_end()});
    let text = render("  - A verdict: {{v|wrap}} End.\n", &long).unwrap();
    assert!(text.lines().count() > 3, "{text}");
    assert!(
        text.lines()
            .all(|l| l.chars().count() <= WRAP && l.starts_with("  ")),
        "{text}"
    );
    assert_eq!(
        text.split_whitespace().collect::<Vec<_>>().join(" "),
        format!("- A verdict: {} End.", long["v"].as_str().unwrap())
    );
}

/// The README's command block names every command and every flag that
/// `skysail <command> --help` lists.
#[test]
fn the_readme_lists_every_command_and_flag() {
    let readme = std::fs::read_to_string(crate::root().join("README.md")).unwrap();
    let start = readme.find("## Commands").expect("a Commands section");
    let block: String = readme[start..]
        .lines()
        .skip(1)
        .take_while(|l| !l.starts_with("## "))
        .filter(|l| l.starts_with("    "))
        .collect::<Vec<_>>()
        .join("\n");
    let commands = [
        "run",
        "merge",
        "report",
        "compare",
        "sweep",
        "optimize",
        "bench",
        "devices",
        "table show",
        "table export",
        "table check",
        "table plot",
        "wind sample",
        "wind fit",
    ];
    let mut missing = Vec::new();
    for c in commands {
        if !block.contains(&format!("skysail {c}")) {
            missing.push(format!("skysail {c}"));
        }
        let help = crate::skysail()
            .args(c.split(' '))
            .arg("--help")
            .output()
            .unwrap();
        assert!(help.status.success(), "skysail {c} --help");
        for line in String::from_utf8_lossy(&help.stdout).lines() {
            let Some(flag) = line
                .trim_start()
                .split([' ', ','])
                .find(|w| w.starts_with("--"))
            else {
                continue;
            };
            let named = line.trim_start().starts_with("--") || line.trim_start().starts_with('-');
            if named && flag != "--help" && !block.contains(flag) {
                missing.push(format!("skysail {c} {flag}"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "README.md's Commands block lacks: {missing:?}"
    );
}

/// The documents read as prose: no line longer than `WIDTH` characters, in
/// the text written by hand and in the generated text alike (a template's
/// own lines may be longer, since its paths are).
#[test]
fn no_document_line_is_longer_than_the_width() {
    let mut long = Vec::new();
    for file in documents() {
        let doc = std::fs::read_to_string(&file).unwrap();
        for (i, line) in doc.lines().enumerate() {
            let n = line.chars().count();
            if n > WIDTH {
                long.push(format!("{}:{}: {n} characters", file.display(), i + 1));
            }
        }
    }
    assert!(
        long.is_empty(),
        "lines longer than {WIDTH} characters:\n{}",
        long.join("\n")
    );
}
