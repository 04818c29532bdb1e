//! The binaries as a user runs them: exit codes (src/cli.rs: 0 ok, 1 usage,
//! 2 bad input, 3 an event that cannot be processed, 4 I/O), outputs that
//! appear only when complete, a full disk, a closed pipe, and the accounting
//! of every event in the summaries.
//!
//! quirk-observe's binary is covered in tests/observe.rs.

mod common;

use quirk_merge::{io, Event};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const CONVERT: &str = env!("CARGO_BIN_EXE_quirk-convert");
const MERGE: &str = env!("CARGO_BIN_EXE_quirk-merge");

/// What a finished run gave.
struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

impl From<std::process::Output> for Run {
    fn from(out: std::process::Output) -> Self {
        Run {
            code: out.status.code(),
            stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        }
    }
}

fn run(program: &str, args: &[&str]) -> Run {
    let out = Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .unwrap_or_else(|e| panic!("{program}: {e}"));
    Run::from(out)
}

fn name_of(program: &str) -> &str {
    Path::new(program)
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or(program)
}

fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("temp dir")
}

fn path_str(p: &Path) -> &str {
    p.to_str().expect("utf-8 temp path")
}

/// The temporary files an output leaves beside its name (`.NAME.part-PID`).
fn part_files(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .expect("read dir")
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with('.') && n.contains(".part-"))
        .collect()
}

fn read_events(path: &Path) -> Vec<Event> {
    let mut reader = io::open_reader(path_str(path)).unwrap_or_else(|e| panic!("{e}"));
    let mut events = Vec::new();
    let mut event = Event::new();
    while reader
        .read_event(&mut event)
        .unwrap_or_else(|e| panic!("{e}"))
    {
        events.push(event.clone());
    }
    events
}

// ---------------------------------------------------------------------------
// A production file: g g -> 8 -8 (m = 1000 GeV)

const QUIRK_MASS: f64 = 1000.0;

/// An LHE file of `n` events g g -> 8 -8 at m = 1000 GeV, momentum balanced
/// (a pair at rest in its frame, boosted along z); events numbered in `bad`
/// (1-based) are g g -> g g instead: no quirk pair.
fn production_lhe(n: usize, bad: &[usize]) -> String {
    let mut out = String::from(
        "<LesHouchesEvents version=\"3.0\">\n<header>\n</header>\n<init>\n 2212 2212 6500 6500 0 0 247000 247000 3 1\n 1.0 0.01 1.0 1\n</init>\n",
    );
    for i in 0..n {
        let half = QUIRK_MASS + 100.0 + 20.0 * i as f64; // energy of each quirk in the pair frame
        let p = (half * half - QUIRK_MASS * QUIRK_MASS).sqrt();
        let (theta, phi) = (0.3 + 0.2 * (i % 10) as f64, 0.7 * i as f64);
        let q = [
            p * theta.sin() * phi.cos(),
            p * theta.sin() * phi.sin(),
            p * theta.cos(),
        ];
        let beta = 0.05 * (i % 7) as f64 - 0.15;
        let gamma = 1.0 / (1.0 - beta * beta).sqrt();
        let boost = |pz: f64, e: f64| (gamma * (pz + beta * e), gamma * (e + beta * pz));
        let (g1z, g1e) = boost(half, half);
        let (g2z, g2e) = boost(-half, half);
        let (qz, qe) = boost(q[2], half);
        let (bz, be) = boost(-q[2], half);
        let is_bad = bad.contains(&(i + 1));
        let (id, mass, c1, c2) = if is_bad {
            (21, 0.0, (501, 504), (504, 503))
        } else {
            (8, QUIRK_MASS, (501, 0), (0, 503))
        };
        out.push_str(&format!(
            "<event>\n 4 1 1.0 {QUIRK_MASS} 0.0078 0.118\n\
             21 -1 0 0 501 502 0 0 {g1z:?} {g1e:?} 0 0 9\n\
             21 -1 0 0 502 503 0 0 {g2z:?} {g2e:?} 0 0 9\n\
             {id} 1 1 2 {} {} {:?} {:?} {qz:?} {qe:?} {mass:?} 0 9\n\
             {} 1 1 2 {} {} {:?} {:?} {bz:?} {be:?} {mass:?} 0 9\n</event>\n",
            c1.0,
            c1.1,
            q[0],
            q[1],
            if is_bad { 21 } else { -8 },
            c2.0,
            c2.1,
            -q[0],
            -q[1],
        ));
    }
    out.push_str("</LesHouchesEvents>\n");
    out
}

/// Write `text` to `dir/name` and return the path.
fn file(dir: &Path, name: &str, text: impl AsRef<[u8]>) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write input");
    path
}

#[test]
fn the_production_file_is_balanced_and_reads() {
    let dir = tempdir();
    let path = file(dir.path(), "prod.lhe", production_lhe(6, &[]));
    let events = read_events(&path);
    assert_eq!(events.len(), 6);
    for e in &events {
        let mut sum = [0.0f64; 4];
        for p in &e.particles[2..] {
            let sign = if p.status == 1 { 1.0 } else { -1.0 };
            let m = &p.momentum;
            for (s, v) in sum.iter_mut().zip([m.px, m.py, m.pz, m.e]) {
                *s += sign * v;
            }
        }
        assert!(sum.iter().all(|s| s.abs() < 1e-9), "{sum:?}");
        let quirks: Vec<i32> = e.final_state().map(|p| p.pdg_id).collect();
        assert_eq!(quirks, [8, -8]);
    }
}

// ---------------------------------------------------------------------------
// Exit codes

#[test]
fn help_and_version_exit_0_and_help_shows_the_examples() {
    for (program, example) in [
        (CONVERT, "quirk-convert events.lhe.gz events.hepmc2"),
        (
            MERGE,
            "quirk-merge signal.lhe --efrac 0.6 --jets scalar_gg.hepmc2.gz",
        ),
    ] {
        let r = run(program, &["--help"]);
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        assert!(r.stdout.contains("Examples:"), "{}", r.stdout);
        assert!(r.stdout.contains(example), "{}", r.stdout);
        let r = run(program, &["--version"]);
        assert_eq!(r.code, Some(0));
        assert_eq!(r.stdout.trim(), format!("{} 0.1.0", name_of(program)));
    }
}

/// `--help` and `--version` are written as every other output: a full disk is an I/O
/// error (exit 4, named), a reader that went away ends quietly (exit 0). clap's own
/// printing ignored the write error: `--help > /dev/full` exited 0 with nothing written.
#[test]
fn help_and_version_fail_on_a_full_disk_and_end_quietly_on_a_closed_pipe() {
    const OBSERVE: &str = env!("CARGO_BIN_EXE_quirk-observe");
    for program in [CONVERT, MERGE, OBSERVE] {
        for args in [&["--help"][..], &["--version"], &["model", "--help"]] {
            if program != OBSERVE && args.len() > 1 {
                continue;
            }
            let mut child = Command::new(program)
                .args(args)
                .stdin(Stdio::null())
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .expect("spawn");
            drop(child.stdout.take()); // the reader goes away before anything is written
            let out = child.wait_with_output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(0), "{program} {args:?}: {err}");
            assert_eq!(err, "", "{program} {args:?}");
            if !Path::new("/dev/full").exists() {
                println!("no /dev/full here: the full-disk case is not tested");
                continue;
            }
            let full = std::fs::OpenOptions::new()
                .write(true)
                .open("/dev/full")
                .unwrap();
            let out = Command::new(program)
                .args(args)
                .stdin(Stdio::null())
                .stdout(full)
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(4), "{program} {args:?}: {err}");
            assert!(
                err.ends_with(": -: No space left on device (os error 28)\n")
                    && err.starts_with(name_of(program)),
                "{program} {args:?}: {err}"
            );
        }
    }
}

#[test]
fn usage_errors_exit_1_and_write_nothing() {
    let dir = tempdir();
    let prod = file(dir.path(), "prod.lhe", production_lhe(2, &[]));
    let prod = path_str(&prod);
    let out = dir.path().join("out.hepmc2");
    let out_s = path_str(&out);
    let cases: Vec<(&str, Vec<&str>, &str)> = vec![
        (MERGE, vec![prod, "--efrac", "0.5", "--bogus"], "--bogus"),
        (
            MERGE,
            vec!["-", "--efrac", "0.5", "--chunk", "1/2", "-o", out_s],
            "--chunk needs the number of events before reading: give files, not standard input",
        ),
        (
            CONVERT,
            vec!["-", out_s, "--chunk", "1/2"],
            "--chunk needs the number of events before reading: give files, not standard input",
        ),
        (
            MERGE,
            vec![prod, "--efrac", "2", "-o", out_s],
            "--efrac must be in [0, 1], found 2",
        ),
        (
            MERGE,
            vec![prod, "--efrac=-0.1", "-o", out_s],
            "--efrac must be in [0, 1], found -0.1",
        ),
        (
            MERGE,
            vec![prod, "--efrac", "0.5", "--temperature", "-1", "-o", out_s],
            "--temperature must be in [0.001, 10] GeV, found -1",
        ),
        (
            MERGE,
            vec![prod, "--efrac", "-0.5", "-o", out_s],
            "--efrac must be in [0, 1], found -0.5",
        ),
        (
            MERGE,
            vec![
                prod,
                "--efrac",
                "0.5",
                "--mass-tolerance",
                "-1",
                "-o",
                out_s,
            ],
            "--mass-tolerance must be a number >= 0, found -1",
        ),
        (
            MERGE,
            vec![prod, "--efrac", "0.5", "--temperature=-1", "-o", out_s],
            "--temperature must be in [0.001, 10] GeV, found -1",
        ),
        (
            MERGE,
            vec![prod, "--efrac", "0.5", "--temperature", "0", "-o", out_s],
            "--temperature must be in [0.001, 10] GeV, found 0",
        ),
        (MERGE, vec![prod, "-o", out_s], "--efrac"),
        (
            MERGE,
            vec![prod, "--efrac", "0.5", "--chunk", "3/2", "-o", out_s],
            "chunk 3/2: need 1 <= I <= N",
        ),
        (
            MERGE,
            vec![prod, "--efrac", "0.5", "--threads", "257", "-o", out_s],
            "--threads",
        ),
        (
            MERGE,
            vec![prod, "--efrac", "0.5", "--format", "lhco", "-o", out_s],
            "unknown output format 'lhco'",
        ),
        (
            MERGE,
            vec![
                prod,
                "--efrac",
                "0.5",
                "--strict",
                "--skip-bad",
                "-o",
                out_s,
            ],
            "--skip-bad",
        ),
        // i32::MIN has no antiparticle id: a usage error, not an error for every event
        (
            MERGE,
            vec![
                prod,
                "--efrac",
                "0.5",
                "--quirk-pid",
                "-2147483648",
                "-o",
                out_s,
            ],
            "--quirk-pid -2147483648 has no antiparticle id",
        ),
        (CONVERT, vec![prod, out_s, "--bogus"], "--bogus"),
        (CONVERT, vec![prod], "give an input and an output file"),
        (
            CONVERT,
            vec![prod, out_s, "--to", "xyz"],
            "unknown format 'xyz'",
        ),
        (
            CONVERT,
            vec![prod, out_s, "--precision", "0"],
            "--precision",
        ),
        (
            CONVERT,
            vec![prod, out_s, "--chunk", "0/4"],
            "chunk 0/4: need 1 <= I <= N",
        ),
        (CONVERT, vec![prod, out_s, "--json"], "--info"),
        // standard input read twice: the second reader got the middle of the stream
        (
            MERGE,
            vec!["-", "--jets", "-", "--efrac", "0.5", "-o", out_s],
            "standard input ('-') is given twice: it can be read only once",
        ),
        (
            CONVERT,
            vec!["-", "-", out_s],
            "standard input ('-') is given twice: it can be read only once",
        ),
        (
            CONVERT,
            vec!["--info", "-", prod, "-"],
            "standard input ('-') is given twice: it can be read only once",
        ),
    ];
    for (program, args, says) in &cases {
        let r = run(program, args);
        assert_eq!(
            r.code,
            Some(1),
            "{} {args:?}: {}",
            name_of(program),
            r.stderr
        );
        assert!(
            r.stderr.contains(says),
            "{} {args:?}: {}",
            name_of(program),
            r.stderr
        );
        assert!(!out.exists(), "{args:?} wrote an output");
    }
    // An output name that says no format.
    let odd = dir.path().join("out.txt");
    let r = run(CONVERT, &[prod, path_str(&odd)]);
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(
        r.stderr.contains("cannot tell the output format"),
        "{}",
        r.stderr
    );
    assert!(!odd.exists());
    assert!(part_files(dir.path()).is_empty());
}

/// quirk-merge's messages name its own options: an output name of no known
/// format asks for `--format` (quirk-convert's `--to` is not one of them),
/// `--format jsonl` is what `-o x.jsonl` writes, and a HepMC line too long for
/// Delphes (a production event's 1500 weights) suggests `--max-weights` or
/// `--no-line-limit`, both of which quirk-merge takes.
#[test]
fn merge_messages_name_its_own_options() {
    let dir = tempdir();
    let prod = file(dir.path(), "prod.lhe", production_lhe(2, &[]));
    let p = path_str(&prod);
    let odd = dir.path().join("merged.out");
    let r = run(MERGE, &[p, "--efrac", "0.5", "-q", "-o", path_str(&odd)]);
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(
        r.stderr.contains("cannot tell the output format") && r.stderr.contains("give --format"),
        "{}",
        r.stderr
    );
    assert!(!r.stderr.contains("--to"), "{}", r.stderr);
    let by_name = dir.path().join("merged.jsonl");
    let r = run(
        MERGE,
        &[p, "--efrac", "0.5", "-q", "-o", path_str(&by_name)],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let r = run(
        MERGE,
        &[
            p,
            "--efrac",
            "0.5",
            "-q",
            "--format",
            "jsonl",
            "-o",
            path_str(&odd),
        ],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(
        std::fs::read(&odd).unwrap(),
        std::fs::read(&by_name).unwrap()
    );

    let names: String = (0..1500)
        .map(|i| format!("<weight id='rwgt_{i}'> variation {i} </weight>\n"))
        .collect();
    let values: String = (0..1500)
        .map(|i| format!("<wgt id='rwgt_{i}'> 0.5 </wgt>\n"))
        .collect();
    let many = production_lhe(2, &[])
        .replace("<header>\n", &format!("<header>\n<initrwgt>\n<weightgroup name='scale'>\n{names}</weightgroup>\n</initrwgt>\n"))
        .replace("</event>\n", &format!("<rwgt>\n{values}</rwgt>\n</event>\n"));
    let many = file(dir.path(), "many.lhe", many);
    let out = dir.path().join("many.hepmc2");
    let base = [
        path_str(&many),
        "--efrac",
        "0.5",
        "-q",
        "-o",
        path_str(&out),
    ];
    let r = run(MERGE, &base);
    assert_eq!(r.code, Some(3), "{}", r.stderr);
    assert!(
        r.stderr
            .contains("keep fewer weights (--max-weights N) or allow long lines (--no-line-limit)"),
        "{}",
        r.stderr
    );
    assert!(!out.exists());
    for extra in [["--no-line-limit", ""], ["--max-weights", "10"]] {
        let mut args = base.to_vec();
        args.extend(extra.iter().filter(|a| !a.is_empty()));
        let r = run(MERGE, &args);
        assert_eq!(r.code, Some(0), "{extra:?}: {}", r.stderr);
        assert_eq!(read_events(&out).len(), 2);
    }
}

/// Run with a time limit: a run that does not end in `secs` is killed and the test fails.
fn run_with_timeout(program: &str, args: &[&str], secs: u64) -> Run {
    let mut child = Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{program}: {e}"));
    let start = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if start.elapsed() > Duration::from_secs(secs) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{} {args:?} did not finish in {secs} s", name_of(program));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().expect("output");
    Run::from(out)
}

/// `--temperature` takes [0.001, 10] GeV: a subnormal value (whose m/T overflowed, and the
/// sampler's Bessel sum then never ended) and values far outside are usage errors; the ends
/// of the range run promptly.
#[test]
fn merge_temperature_is_checked_against_its_range_and_never_hangs() {
    let dir = tempdir();
    let prod = file(dir.path(), "prod.lhe", production_lhe(2, &[]));
    let prod = path_str(&prod);
    let out = dir.path().join("out.hepmc2");
    let out_s = path_str(&out);
    for t in [
        "1e-315", "5e-324", "1e-309", "1e-6", "1e-4", "1e3", "1e6", "nan", "inf",
    ] {
        let r = run_with_timeout(
            MERGE,
            &[
                "/dev/null",
                "--efrac",
                "0.5",
                "--temperature",
                t,
                "-o",
                out_s,
            ],
            60,
        );
        assert_eq!(r.code, Some(1), "T = {t}: {}", r.stderr);
        assert!(
            r.stderr
                .contains("--temperature must be in [0.001, 10] GeV, found"),
            "T = {t}: {}",
            r.stderr
        );
        assert!(!out.exists(), "T = {t} wrote an output");
    }
    for t in ["0.001", "0.15", "10"] {
        let r = run_with_timeout(
            MERGE,
            &[prod, "--efrac", "1", "--temperature", t, "-q", "-o", out_s],
            60,
        );
        assert_eq!(r.code, Some(0), "T = {t}: {}", r.stderr);
        assert_eq!(read_events(&out).len(), 2, "T = {t}");
    }
}

#[test]
fn bad_input_exits_2_naming_file_and_line() {
    let dir = tempdir();
    let good = production_lhe(3, &[]);
    let cut = &good[..good.len() - 200];
    // the same weight id twice in event 2 (one of its values would be lost)
    let mut twice = good.clone();
    let second = twice.match_indices("</event>\n").nth(1).unwrap().0;
    twice.insert_str(
        second,
        "<rwgt>\n<wgt id='a'> 1 </wgt>\n<wgt id='a'> 2 </wgt>\n</rwgt>\n",
    );
    let cases = [
        (
            "cut.lhe",
            cut.as_bytes().to_vec(),
            "cut.lhe:26 (event 3): unexpected end of input: the input ends inside an event",
        ),
        (
            "garbage.hepmc",
            b"this is no event file\n".to_vec(),
            "garbage.hepmc: cannot recognise the format",
        ),
        (
            "empty.lhe",
            Vec::new(),
            "empty.lhe: cannot recognise the format: the input is empty",
        ),
        (
            "twice.lhe",
            twice.into_bytes(),
            "twice.lhe:23 (event 2): the weight id 'a' is given twice in this event",
        ),
    ];
    for (name, bytes, says) in cases {
        let input = file(dir.path(), name, &bytes);
        let out = dir.path().join(format!("{name}.out.hepmc3"));
        for r in [
            run(CONVERT, &[path_str(&input), path_str(&out)]),
            run(
                MERGE,
                &[path_str(&input), "--efrac", "0.5", "-o", path_str(&out)],
            ),
        ] {
            assert_eq!(r.code, Some(2), "{name}: {}", r.stderr);
            assert!(r.stderr.contains(says), "{name}: {}", r.stderr);
            assert!(r.stderr.contains(": error: "), "{}", r.stderr);
            assert!(!out.exists(), "{name}: output left");
        }
    }
    assert!(part_files(dir.path()).is_empty());
}

#[test]
fn missing_inputs_and_directories_exit_4() {
    let dir = tempdir();
    let prod = file(dir.path(), "prod.lhe", production_lhe(2, &[]));
    let missing = dir.path().join("missing.lhe");
    let sub = dir.path().join("a_directory.lhe");
    std::fs::create_dir(&sub).unwrap();
    let out = dir.path().join("out.hepmc2");
    let (m, s, o, p) = (
        path_str(&missing),
        path_str(&sub),
        path_str(&out),
        path_str(&prod),
    );
    let cases: Vec<(&str, Vec<&str>, String)> = vec![
        (
            CONVERT,
            vec![m, o],
            format!("{m}: No such file or directory"),
        ),
        (CONVERT, vec![s, o], format!("{s}: is a directory")),
        (
            CONVERT,
            vec![p, m, o],
            format!("{m}: No such file or directory"),
        ),
        (
            MERGE,
            vec![m, "--efrac", "0.5", "-o", o],
            format!("{m}: No such file or directory"),
        ),
        (
            MERGE,
            vec![s, "--efrac", "0.5", "-o", o],
            format!("{s}: is a directory"),
        ),
        (
            MERGE,
            vec![p, "--efrac", "0.5", "--jets", m, "-o", o],
            format!("{m}: No such file or directory"),
        ),
    ];
    for (program, args, says) in cases {
        let r = run(program, &args);
        assert_eq!(r.code, Some(4), "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains(&says), "{args:?}: {}", r.stderr);
        assert!(!out.exists());
    }
    // An output in a directory that does not exist.
    let nowhere = dir.path().join("no/such/dir/out.hepmc2");
    let r = run(CONVERT, &[p, path_str(&nowhere)]);
    assert_eq!(r.code, Some(4), "{}", r.stderr);
    // named by the output given, not by its temporary name beside it
    let no = dir.path().join("no");
    let says = format!(
        "{}: cannot create it: the directory {} does not exist",
        path_str(&nowhere),
        path_str(&no.join("such/dir"))
    );
    assert!(r.stderr.contains(&says), "{}", r.stderr);
    assert!(!r.stderr.contains(".part-"), "{}", r.stderr);
}

/// Run `program` with `input` on its standard input.
fn run_with_stdin(program: &str, args: &[&str], input: &[u8]) -> Run {
    let mut child = Command::new(program)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{program}: {e}"));
    let mut stdin = child.stdin.take().unwrap();
    let input = input.to_vec();
    let feeder = std::thread::spawn(move || {
        let _ = stdin.write_all(&input);
    });
    let out = child.wait_with_output().unwrap();
    feeder.join().unwrap();
    Run::from(out)
}

/// Standard input joined with files, first or after them: it is read once
/// (the join's look at every input's run information read it to its end
/// before, and the conversion then found it empty), and the output is that
/// of the same files named.
#[test]
fn standard_input_joins_files() {
    let dir = tempdir();
    let a = dir.path().join("a.lhe");
    let b_text = production_lhe(4, &[]);
    std::fs::write(&a, production_lhe(3, &[])).unwrap();
    let b = dir.path().join("b.lhe");
    std::fs::write(&b, &b_text).unwrap();
    let (a, b) = (path_str(&a), path_str(&b));
    for threads in ["1", "2"] {
        for (first, second) in [(a, b), (b, a)] {
            let files = dir.path().join("files.hepmc3");
            let r = run(
                CONVERT,
                &[first, second, path_str(&files), "-q", "--threads", threads],
            );
            assert_eq!(r.code, Some(0), "{}", r.stderr);
            let piped = dir.path().join("piped.hepmc3");
            let args = if first == b {
                ["-", a, path_str(&piped), "-q", "--threads", threads]
            } else {
                [a, "-", path_str(&piped), "-q", "--threads", threads]
            };
            let r = run_with_stdin(CONVERT, &args, b_text.as_bytes());
            assert_eq!(r.code, Some(0), "{args:?}: {}", r.stderr);
            assert_eq!(read_events(&piped).len(), 7, "{args:?}");
            assert!(
                std::fs::read(&piped).unwrap() == std::fs::read(&files).unwrap(),
                "{args:?}: not the output of the files"
            );
        }
    }
    // cross sections that differ, one without an error: combined by event
    // counts, which standard input cannot give before it is read
    let c_text = b_text.replace(" 1.0 0.01 1.0 1\n", " 2.0 0 1.0 1\n");
    assert_ne!(c_text, b_text);
    let out = dir.path().join("combined.hepmc3");
    let r = run_with_stdin(CONVERT, &[a, "-", path_str(&out)], c_text.as_bytes());
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(
        r.stderr.contains("standard input (-) cannot be counted"),
        "{}",
        r.stderr
    );
    assert!(!out.exists());
}

#[test]
fn an_event_that_cannot_be_processed_exits_3() {
    let dir = tempdir();
    let prod = file(dir.path(), "prod.lhe", production_lhe(4, &[3]));
    let out = dir.path().join("out.hepmc2");
    let r = run(
        MERGE,
        &[path_str(&prod), "--efrac", "0.5", "-o", path_str(&out)],
    );
    assert_eq!(r.code, Some(3), "{}", r.stderr);
    assert!(
        r.stderr
            .contains("prod.lhe (event 3, number 3): no heavy non-Standard-Model +id/-id pair"),
        "{}",
        r.stderr
    );
    assert!(!out.exists());
    // A HepMC2 event with a cycle.
    let cycle = "HepMC::Version 2.06.09\nHepMC::IO_GenEvent-START_EVENT_LISTING\n\
        E 1 -1 -1 -1 -1 0 -1 2 10001 10002 0 1 1.5\nU GEV MM\nV -1 0 0 0 0 0 2 1 0\n\
        P 10001 2212 0 0 6500 6500 0.938 4 0 0 -1 0\nP 10002 2212 0 0 -6500 6500 0.938 4 0 0 -1 0\n\
        P 10003 25 0 0 0 13000 125 2 0 0 -2 0\nV -2 0 0 0 0 0 0 2 0\n\
        P 10004 22 0 0 10 10 0 1 0 0 -1 0\nP 10005 22 0 0 -10 10 0 1 0 0 0 0\n\
        HepMC::IO_GenEvent-END_EVENT_LISTING\n";
    let input = file(dir.path(), "cycle.hepmc", cycle);
    let out = dir.path().join("cycle.hepmc3");
    // HepMC2 cannot declare a cycle: the HepMC3 writer declares the one it breaks.
    let r = run(CONVERT, &[path_str(&input), path_str(&out)]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("\nA 0 cycles 1\n"), "{text}");
    assert!(part_files(dir.path()).is_empty());
}

/// LHE events where a beam would get no parton (NUP = 0, a decay with one incoming top and
/// IDBMUP `6 0`) or that carry their own beams (ISTUP -9) convert to HepMC2 (they were refused,
/// exit 3: a synthesised beam attached to no vertex) and to HepMC3 alike: no pdg-0 beam, no
/// beam besides the file's own, the same particles in both.
#[test]
fn lhe_beams_without_partons_convert_to_both_hepmc_formats() {
    let dir = tempdir();
    let pp = "<LesHouchesEvents version=\"3.0\">\n<init>\n 2212 2212 6500 6500 0 0 247000 247000 3 1\n 1.0 0.01 1.0 1\n</init>\n";
    let inputs = [
        (
            "nup0.lhe",
            format!("{pp}<event>\n 0 1 1.0 91.0 0.0075 0.118\n</event>\n<event>\n 2 1 1.0 91.0 0.0075 0.118\n 21 -1 0 0 501 502 0 0 100 100 0 0 9\n 21 -1 0 0 502 501 0 0 -100 100 0 0 9\n</event>\n</LesHouchesEvents>\n"),
            [0, 4],
        ),
        (
            "decay.lhe",
            "<LesHouchesEvents version=\"3.0\">\n<init>\n 6 0 173.0 0.0 0 0 0 0 3 1\n 1.4 0.0 1.0 1\n</init>\n<event>\n 3 1 1.0 173.0 0.0075 0.118\n 6 -1 0 0 501 0 0 0 0 173 173 0 9\n 5 1 1 1 501 0 0 0 67.8 68.0 4.7 0 9\n 24 1 1 1 0 0 0 0 -67.8 105.0 80.4 0 9\n</event>\n</LesHouchesEvents>\n".to_string(),
            [3, 3],
        ),
        (
            "own_beams.lhe",
            format!("{pp}<event>\n 5 1 1.0 91.0 0.0075 0.118\n 2212 -9 0 0 0 0 0 0 6500 6500 0.938 0 9\n 2212 -9 0 0 0 0 0 0 -6500 6500 0.938 0 9\n 21 -1 1 0 501 502 0 0 100 100 0 0 9\n 21 -1 2 0 502 503 0 0 -100 100 0 0 9\n 25 1 3 4 0 0 0 0 0 200 200 0 9\n</event>\n</LesHouchesEvents>\n"),
            [5, 5],
        ),
    ];
    for (name, text, counts) in inputs {
        let input = file(dir.path(), name, text);
        let mut per_format = Vec::new();
        for ext in ["hepmc2", "hepmc3"] {
            let out = dir.path().join(format!("{name}.{ext}"));
            let r = run(CONVERT, &["-q", path_str(&input), path_str(&out)]);
            assert_eq!(r.code, Some(0), "{name} to {ext}: {}", r.stderr);
            let events = read_events(&out);
            let n: Vec<usize> = events.iter().map(|e| e.particles.len()).collect();
            assert_eq!(n, counts[..events.len()], "{name} to {ext}");
            for e in &events {
                assert!(e.particles.iter().all(|p| p.pdg_id != 0), "{name} to {ext}");
                let beams = e.particles.iter().filter(|p| p.status == 4).count();
                assert!(beams <= 2, "{name} to {ext}: {beams} beams");
            }
            per_format.push(n);
        }
        assert_eq!(per_format[0], per_format[1], "{name}");
    }
}

/// A production event whose quirk decays (an LHE decay chain `8 ISTUP 2 -> 6 21`)
/// cannot be merged: exit 3 naming the event and the particle (the old daughters
/// stayed status 1 beside the annihilation and the final state carried the
/// quirk's energy twice); `--skip-bad` skips it, with any thread count.
#[test]
fn a_quirk_that_decays_is_an_event_error() {
    let dir = tempdir();
    let good = production_lhe(3, &[]);
    // event 2: the quirk is a resonance decaying to a top and a gluon
    let events: Vec<&str> = good.split("<event>\n").collect();
    let lines: Vec<String> = events[2].lines().map(str::to_string).collect();
    let quirk: Vec<f64> = lines[3]
        .split_whitespace()
        .skip(6)
        .take(4)
        .map(|x| x.parse().unwrap())
        .collect();
    let mut decayed = format!(" 6{}\n", &lines[0][2..]);
    decayed.push_str(&format!("{}\n{}\n", lines[1], lines[2]));
    decayed.push_str(&lines[3].replacen(" 1 1 2 ", " 2 1 2 ", 1));
    decayed.push('\n');
    decayed.push_str(&format!("{}\n", lines[4]));
    for (id, frac, mass) in [(6, 0.7, 172.5), (21, 0.3, 0.0)] {
        decayed.push_str(&format!(
            " {id} 1 3 3 0 0 {:?} {:?} {:?} {:?} {mass:?} 0 9\n",
            frac * quirk[0],
            frac * quirk[1],
            frac * quirk[2],
            frac * quirk[3]
        ));
    }
    decayed.push_str("</event>\n");
    let rest: String = events[3..]
        .iter()
        .map(|e| format!("<event>\n{e}"))
        .collect();
    let text = format!(
        "{}<event>\n{}<event>\n{decayed}{rest}",
        events[0], events[1]
    );
    assert!(
        !text.contains("</LesHouchesEvents>\n</LesHouchesEvents>")
            && text.ends_with("</LesHouchesEvents>\n")
    );
    let prod = file(dir.path(), "decayed.lhe", text);
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("out{threads}.hepmc2"));
        let args = [
            path_str(&prod),
            "--efrac",
            "0.5",
            "--quirk-pid",
            "8",
            "--threads",
            threads,
            "-o",
            path_str(&out),
        ];
        let r = run(MERGE, &args);
        assert_eq!(r.code, Some(3), "{}", r.stderr);
        assert!(
            r.stderr.contains("decayed.lhe (event 2, number 2): particle 3 (id 8), taken for the quirk, decays into 2 particles")
                && r.stderr.contains("is --quirk-pid 8 the quirk's id?"),
            "{}",
            r.stderr
        );
        assert!(!out.exists());
        let mut skip = args.to_vec();
        skip.push("--skip-bad");
        let r = run(MERGE, &skip);
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        assert!(
            r.stderr.contains("events: 3 in, 2 out, 1 skipped"),
            "{}",
            r.stderr
        );
        assert_eq!(read_events(&out).len(), 2);
    }
}

/// `production_lhe(6)` whose events carry one `<rwgt>` weight of this id.
fn lhe_with_weight_id(id: &str) -> String {
    production_lhe(6, &[]).replace(
        "</event>\n",
        &format!("<rwgt>\n<wgt id='{id}'> 0.5 </wgt>\n</rwgt>\n</event>\n"),
    )
}

/// HepMC2 weight names have no escapes (HepMC 2 and HepMC3 read a name up to
/// the next `"`): a `\` is written as it is, and a name holding `"` cannot be
/// written, an event error (exit 3) that names the weight and suggests HepMC3,
/// with any thread count; quirk-merge's HepMC2 output alike.
#[test]
fn a_weight_name_hepmc2_cannot_hold_exits_3() {
    let dir = tempdir();
    let backslash = file(dir.path(), "bs.lhe", lhe_with_weight_id("pdf\\set"));
    let quote = file(dir.path(), "dq.lhe", lhe_with_weight_id("mu\"R"));
    let says = "HepMC2 output, event 1 (number 1): weight 2 of 2 is named 'mu\"R': a HepMC2 N line cannot hold a '\"'";
    for threads in ["1", "2"] {
        let out = dir.path().join("bs.hepmc2");
        let r = run(
            CONVERT,
            &[path_str(&backslash), path_str(&out), "--threads", threads],
        );
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        let text = std::fs::read_to_string(&out).unwrap();
        assert!(text.contains("\nN 2 \"Weight\" \"pdf\\set\"\n"), "{text}");
        let out = dir.path().join("dq.hepmc2");
        let r = run(
            CONVERT,
            &[path_str(&quote), path_str(&out), "--threads", threads],
        );
        assert_eq!(r.code, Some(3), "{}", r.stderr);
        assert!(r.stderr.contains(says), "{}", r.stderr);
        assert!(
            r.stderr.contains("write HepMC3 output (.hepmc3)"),
            "{}",
            r.stderr
        );
        assert!(!out.exists());
        let r = run(
            MERGE,
            &[
                path_str(&quote),
                "--efrac",
                "0.5",
                "--threads",
                threads,
                "-o",
                path_str(&out),
            ],
        );
        assert_eq!(r.code, Some(3), "{}", r.stderr);
        assert!(r.stderr.contains("is named 'mu\"R'"), "{}", r.stderr);
        assert!(!out.exists());
        // HepMC3 output keeps the name.
        let out = dir.path().join("dq.hepmc3");
        let r = run(CONVERT, &[path_str(&quote), path_str(&out)]);
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        assert!(std::fs::read_to_string(&out)
            .unwrap()
            .contains("\nW Weight\\|mu\"R\n"));
    }
    assert!(part_files(dir.path()).is_empty());
}

/// An `<initrwgt>` id `Weight` (the name XWGTUP gets) renames XWGTUP: the HepMC output has
/// `XWGTUP` and `Weight`, exit 0, with one warning that says so (none with `-q`, none for LHE
/// output), from quirk-convert and quirk-merge, on any thread count. An id `Weight` first met
/// in an event (no `<initrwgt>`) leaves two weights of one name, which HepMC3 refuses: exit 3
/// naming the name (the output had `W Weight\|Weight`, exit 0), while LHE output keeps it.
#[test]
fn an_lhe_weight_id_named_weight_renames_xwgtup_or_is_refused() {
    let dir = tempdir();
    let undeclared = lhe_with_weight_id("Weight");
    let declared = undeclared.replacen(
        "<header>\n",
        "<header>\n<initrwgt>\n<weight id='Weight'> d </weight>\n</initrwgt>\n",
        1,
    );
    let undeclared = file(dir.path(), "u.lhe", undeclared);
    let declared = file(dir.path(), "d.lhe", declared);
    let warning = "warning: an LHE weight id declared in <initrwgt> is 'Weight', the name XWGTUP (the event weight) gets: XWGTUP is named 'XWGTUP' instead";
    for threads in ["1", "2"] {
        for (ext, names) in [
            ("hepmc3", "\nW XWGTUP\\|Weight\n"),
            ("hepmc2", "\nN 2 \"XWGTUP\" \"Weight\"\n"),
        ] {
            let out = dir.path().join(format!("d.{ext}"));
            let r = run(
                CONVERT,
                &[path_str(&declared), path_str(&out), "--threads", threads],
            );
            assert_eq!(r.code, Some(0), "{}", r.stderr);
            assert_eq!(r.stderr.matches(warning).count(), 1, "{}", r.stderr);
            assert!(std::fs::read_to_string(&out).unwrap().contains(names));
            let r = run(
                CONVERT,
                &[
                    path_str(&declared),
                    path_str(&out),
                    "--threads",
                    threads,
                    "-q",
                ],
            );
            assert_eq!((r.code, r.stderr.as_str()), (Some(0), ""));
            let r = run(
                MERGE,
                &[
                    path_str(&declared),
                    "--efrac",
                    "0.5",
                    "--threads",
                    threads,
                    "-o",
                    path_str(&out),
                ],
            );
            assert_eq!(r.code, Some(0), "{}", r.stderr);
            assert_eq!(r.stderr.matches(warning).count(), 1, "{}", r.stderr);
            assert!(std::fs::read_to_string(&out).unwrap().contains(names));
            let out = dir.path().join(format!("u.{ext}"));
            let r = run(
                CONVERT,
                &[path_str(&undeclared), path_str(&out), "--threads", threads],
            );
            assert_eq!(r.code, Some(3), "{}", r.stderr);
            assert!(
                r.stderr
                    .contains("weights 1 and 2 of 2 are both named 'Weight'"),
                "{}",
                r.stderr
            );
            assert!(!out.exists());
        }
        let out = dir.path().join("out.lhe");
        for input in [&undeclared, &declared] {
            let r = run(
                CONVERT,
                &[path_str(input), path_str(&out), "--threads", threads],
            );
            assert_eq!(r.code, Some(0), "{}", r.stderr);
            assert!(!r.stderr.contains("warning"), "{}", r.stderr);
            assert!(std::fs::read_to_string(&out)
                .unwrap()
                .contains("<wgt id=\"Weight\"> 0.5 </wgt>"));
        }
    }
    assert!(part_files(dir.path()).is_empty());
}

// ---------------------------------------------------------------------------
// Accounting

/// Bad events deep in a run of many batches, where worker threads finish out
/// of order and whichever thread finishes the next batch writes it: every
/// thread count reports the first bad event as the sequential run does and
/// leaves no output; with --skip-bad the outputs and the summaries agree.
#[test]
fn parallel_runs_fail_and_skip_like_the_sequential_run() {
    let dir = tempdir();
    let bad = [37, 38, 90];
    let prod = file(dir.path(), "prod.lhe", production_lhe(120, &bad));
    let p = path_str(&prod);
    let mut first: Option<(String, String)> = None;
    for threads in ["1", "2", "3", "5"] {
        let out = dir.path().join(format!("failed{threads}.hepmc2"));
        let r = run(
            MERGE,
            &[
                p,
                "--efrac",
                "0.3",
                "--threads",
                threads,
                "-o",
                path_str(&out),
            ],
        );
        assert_eq!(r.code, Some(3), "--threads {threads}: {}", r.stderr);
        let last = r.stderr.lines().last().unwrap_or("").to_string();
        assert!(
            last.contains("(event 37, number 37)"),
            "--threads {threads}: {last}"
        );
        assert!(
            !out.exists(),
            "--threads {threads}: a partial output was left"
        );
        assert!(part_files(dir.path()).is_empty(), "--threads {threads}");

        let out = dir.path().join(format!("skipped{threads}.hepmc2"));
        let r = run(
            MERGE,
            &[
                p,
                "--efrac",
                "0.3",
                "--skip-bad",
                "--threads",
                threads,
                "-o",
                path_str(&out),
            ],
        );
        assert_eq!(r.code, Some(0), "--threads {threads}: {}", r.stderr);
        assert!(
            r.stderr.contains("events: 120 in, 117 out, 3 skipped\n"),
            "--threads {threads}: {}",
            r.stderr
        );
        let bytes = String::from_utf8(std::fs::read(&out).unwrap()).unwrap();
        assert_eq!(bytes.matches("\nE ").count(), 117);
        match &first {
            None => first = Some((last, bytes)),
            Some((msg, b)) => {
                assert_eq!(&last, msg, "--threads {threads}: another error");
                assert!(
                    b == &bytes,
                    "--threads {threads} changes the --skip-bad output"
                );
            }
        }
    }
}

#[test]
fn merge_skip_bad_lists_every_skipped_event_and_strict_fails() {
    let dir = tempdir();
    let prod = file(dir.path(), "prod.lhe", production_lhe(6, &[3, 5]));
    let p = path_str(&prod);
    let why = "no heavy non-Standard-Model +id/-id pair (non-Standard-Model ids present: []; give --quirk-pid)";
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("merged{threads}.hepmc2"));
        let r = run(
            MERGE,
            &[
                p,
                "--efrac",
                "0.5",
                "--skip-bad",
                "--threads",
                threads,
                "-o",
                path_str(&out),
            ],
        );
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        assert!(
            r.stderr.contains("events: 6 in, 4 out, 2 skipped\n"),
            "{}",
            r.stderr
        );
        for n in [3, 5] {
            let line = format!("  skipped event {n}: {p} (event {n}, number {n}): {why}\n");
            assert!(r.stderr.contains(&line), "{}", r.stderr);
        }
        let events = read_events(&out);
        assert_eq!(events.len(), 4);
        outputs.push(std::fs::read(&out).unwrap());
    }
    assert_eq!(outputs[0], outputs[1], "--threads changes the output");
    // --strict: the first bad event is an error; nothing is written.
    let out = dir.path().join("strict.hepmc2");
    let r = run(
        MERGE,
        &[p, "--efrac", "0.5", "--strict", "-o", path_str(&out)],
    );
    assert_eq!(r.code, Some(3), "{}", r.stderr);
    assert!(
        r.stderr.contains(&format!(
            "quirk-merge: error: {p} (event 3, number 3): {why}"
        )),
        "{}",
        r.stderr
    );
    assert!(!out.exists());
    // A clean file merges under --strict.
    let clean = file(dir.path(), "clean.lhe", production_lhe(3, &[]));
    let r = run(
        MERGE,
        &[
            path_str(&clean),
            "--efrac",
            "0.5",
            "--strict",
            "-o",
            path_str(&out),
        ],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(
        r.stderr.contains("events: 3 in, 3 out, 0 skipped\n"),
        "{}",
        r.stderr
    );
    assert_eq!(read_events(&out).len(), 3);
    assert!(part_files(dir.path()).is_empty());
}

#[test]
fn convert_accounts_for_every_event_read() {
    let dir = tempdir();
    let prod = file(dir.path(), "prod.lhe", production_lhe(6, &[]));
    let p = path_str(&prod);
    let out = dir.path().join("out.hepmc3");
    let o = path_str(&out);
    let cases: Vec<(Vec<&str>, &str, usize)> = vec![
        (vec![], "6 events read, 6 written, 0 skipped before the selection (--skip/--chunk), 0 dropped\n", 6),
        (vec!["--strict"], "6 events read, 6 written, 0 skipped before the selection (--skip/--chunk), 0 dropped\n", 6),
        (vec!["--skip", "2", "-n", "3"], "5 events read, 3 written, 2 skipped before the selection (--skip/--chunk), 0 dropped; stopped at the end of the selection (-n/--chunk), later events not read\n", 3),
        (vec!["--chunk", "2/3", "--strict"], "4 events read, 2 written, 2 skipped before the selection (--skip/--chunk), 0 dropped; stopped at the end of the selection (-n/--chunk), later events not read\n", 2),
        (vec!["--skip", "10"], "6 events read, 0 written, 6 skipped before the selection (--skip/--chunk), 0 dropped\nquirk-convert: warning: --skip 10 passes over all 6 events of the input: 0 events written\n", 0),
    ];
    for (flags, says, n) in cases {
        let mut args = vec![p, o];
        args.extend(&flags);
        let r = run(CONVERT, &args);
        assert_eq!(r.code, Some(0), "{flags:?}: {}", r.stderr);
        assert_eq!(r.stderr, format!("quirk-convert: {says}"), "{flags:?}");
        assert_eq!(read_events(&out).len(), n, "{flags:?}");
    }
    // Two inputs count as one stream.
    let r = run(CONVERT, &[p, p, o, "--skip", "4", "-n", "5"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(
        r.stderr
            .starts_with("quirk-convert: 9 events read, 5 written, 4 skipped"),
        "{}",
        r.stderr
    );
    let numbers: Vec<i64> = read_events(&out).iter().map(|e| e.number).collect();
    assert_eq!(numbers, [5, 6, 1, 2, 3]);
}

/// A `--skip` that passes over every event wrote an empty output without a word (quirk-merge's
/// summary said `0 in, 0 out`): both tools warn, naming the events the input had, on any
/// number of threads; a `--skip` inside the input, or `-n 0`, does not.
#[test]
fn a_skip_past_the_end_is_a_warning_in_both_tools() {
    let dir = tempdir();
    let prod = file(dir.path(), "prod.lhe", production_lhe(6, &[]));
    let p = path_str(&prod);
    let out = dir.path().join("out.hepmc2");
    let o = path_str(&out);
    for threads in ["1", "2"] {
        for skip in ["6", "10"] {
            let r = run(
                MERGE,
                &[
                    p,
                    "--efrac",
                    "0.5",
                    "--skip",
                    skip,
                    "--threads",
                    threads,
                    "-o",
                    o,
                ],
            );
            assert_eq!(r.code, Some(0), "{}", r.stderr);
            assert!(
                r.stderr.starts_with("quirk-merge: events: 0 in, 0 out, 0 skipped\n")
                    && r.stderr.ends_with(&format!("\nquirk-merge: warning: --skip {skip} passes over all 6 events of the production file: 0 events merged\n")),
                "--threads {threads} --skip {skip}: {}",
                r.stderr
            );
            assert!(read_events(&out).is_empty());
            let r = run(CONVERT, &[p, o, "--skip", skip, "--threads", threads]);
            assert_eq!(r.code, Some(0), "{}", r.stderr);
            assert_eq!(
                r.stderr,
                format!("quirk-convert: 6 events read, 0 written, 6 skipped before the selection (--skip/--chunk), 0 dropped\nquirk-convert: warning: --skip {skip} passes over all 6 events of the input: 0 events written\n"),
                "--threads {threads} --skip {skip}"
            );
        }
        for flags in [&["--skip", "5"][..], &["--skip", "10", "-n", "0"]] {
            let mut args = vec![p, "--efrac", "0.5", "--threads", threads, "-o", o];
            args.extend(flags);
            let r = run(MERGE, &args);
            assert_eq!(r.code, Some(0), "{}", r.stderr);
            assert!(!r.stderr.contains("warning"), "{flags:?}: {}", r.stderr);
            let mut args = vec![p, o, "--threads", threads];
            args.extend(flags);
            let r = run(CONVERT, &args);
            assert_eq!(r.code, Some(0), "{}", r.stderr);
            assert!(!r.stderr.contains("warning"), "{flags:?}: {}", r.stderr);
        }
    }
}

/// A pipe as input (`<(zcat events.lhe.gz)`), with threads: read once, as it
/// comes (the pieces need a regular file; a pipe takes the other parallel path).
#[test]
fn convert_reads_a_pipe_with_threads_like_a_file() {
    let dir = tempdir();
    let text = production_lhe(300, &[]);
    let prod = file(dir.path(), "prod.lhe", &text);
    let one = dir.path().join("one.hepmc3");
    let r = run(
        CONVERT,
        &[path_str(&prod), path_str(&one), "--threads", "1", "-q"],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let fifo = dir.path().join("fifo");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("NOTICE: mkfifo not available: pipe input not tested");
        return;
    }
    let writer = {
        let (fifo, text) = (fifo.clone(), text.clone());
        std::thread::spawn(move || std::fs::write(fifo, text))
    };
    let two = dir.path().join("two.hepmc3");
    let mut child = Command::new(CONVERT)
        .args([path_str(&fifo), path_str(&two), "--threads", "2", "-q"])
        .stdin(Stdio::null())
        .spawn()
        .unwrap();
    // a pipe opened twice would wait for a second writer forever: fail instead
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > std::time::Duration::from_secs(60) {
            let _ = child.kill();
            let _ = std::fs::OpenOptions::new().write(true).open(&fifo); // unblock
            panic!("quirk-convert on a pipe did not finish in 60 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    writer.join().unwrap().unwrap();
    assert!(status.success());
    assert!(std::fs::read(&one).unwrap() == std::fs::read(&two).unwrap());
}

// ---------------------------------------------------------------------------
// Outputs

/// Wait until `cond` holds (or fail after 30 s: the machine may be busy).
fn wait_for(what: &str, mut cond: impl FnMut() -> bool) {
    let start = Instant::now();
    while !cond() {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Start `program` with `args` reading standard input, feed it `first`, and wait until its
/// temporary output for `name` in `dir` exists: the child, its standard input (still open)
/// and the temporary file's path. (Standard error is piped: read it after the end.)
fn start_on_part(
    program: &str,
    args: &[&str],
    first: &[u8],
    dir: &Path,
    name: &str,
) -> (Child, std::process::ChildStdin, PathBuf) {
    let mut child = Command::new(program)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let mut stdin = child.stdin.take().unwrap();
    stdin.write_all(first).unwrap();
    stdin.flush().unwrap();
    let part = dir.join(format!(".{name}.part-{}", child.id()));
    wait_for("the temporary output", || part.exists());
    (child, stdin, part)
}

/// Feed a production file through standard input in two parts: after the
/// first, the output exists only under its temporary name beside the final
/// one; after the end, only under its final name.
#[test]
fn outputs_are_written_beside_their_name_and_renamed_when_complete() {
    let dir = tempdir();
    let text = production_lhe(8, &[]);
    let half = text.match_indices("</event>\n").nth(3).unwrap().0 + 9;
    for (program, name) in [(CONVERT, "conv.hepmc3"), (MERGE, "merged.hepmc2")] {
        let out = dir.path().join(name);
        let o = path_str(&out);
        let args: Vec<&str> = if program == CONVERT {
            vec!["-", o, "-q"]
        } else {
            vec!["-", "--efrac", "0.3", "-q", "-o", o]
        };
        let (mut child, mut stdin, part) =
            start_on_part(program, &args, &text.as_bytes()[..half], dir.path(), name);
        assert!(!out.exists(), "{name} exists before the input ended");
        stdin.write_all(&text.as_bytes()[half..]).unwrap();
        drop(stdin);
        let status = child.wait().unwrap();
        let mut err = String::new();
        child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut err)
            .unwrap();
        assert!(status.success(), "{name}: {err}");
        assert!(!part.exists(), "{name}: temporary file left");
        assert_eq!(read_events(&out).len(), 8, "{name}");
    }
    assert!(part_files(dir.path()).is_empty());
}

/// A run ended by SIGTERM, SIGINT or SIGHUP while its output is half written removes the
/// temporary file and exits with the shell's status 128 + signal (143, 130, 129): exit codes,
/// not a death by the signal, so `ExitStatus::code()` tells them. Standard input stays open, so
/// the run would go on waiting without the signal.
#[test]
fn a_signal_removes_the_temporary_output_and_exits_128_plus_its_number() {
    const OBSERVE: &str = env!("CARGO_BIN_EXE_quirk-observe");
    let text = production_lhe(8, &[]);
    let half = text.match_indices("</event>\n").nth(3).unwrap().0 + 9;
    let ignored = quirk_merge::cli::ignored_signals();
    let cases = [
        (CONVERT, "TERM", 15, "conv.hepmc3"),
        (CONVERT, "INT", 2, "conv.hepmc2.gz"),
        (MERGE, "HUP", 1, "merged.hepmc2"),
        (MERGE, "TERM", 15, "merged.lhe"),
        (OBSERVE, "INT", 2, "obs.csv"),
    ];
    for (program, signal, number, name) in cases {
        if ignored & (1 << (number - 1)) != 0 {
            eprintln!("SIG{signal} is ignored here (and so in the child): not tested");
            continue;
        }
        let dir = tempdir();
        let out = dir.path().join(name);
        let o = path_str(&out);
        let args: Vec<&str> = match name_of(program) {
            "quirk-convert" => vec!["-", o, "-q"],
            "quirk-merge" => vec!["-", "--efrac", "0.3", "-q", "-o", o],
            _ => vec!["observe", "-", "-o", o],
        };
        let (mut child, stdin, _) =
            start_on_part(program, &args, &text.as_bytes()[..half], dir.path(), name);
        let pid = child.id();
        let kill = Command::new("kill")
            .args(["-s", signal, &pid.to_string()])
            .status()
            .expect("kill");
        assert!(kill.success());
        let start = Instant::now();
        let status = loop {
            if let Some(status) = child.try_wait().unwrap() {
                break status;
            }
            if start.elapsed() > Duration::from_secs(30) {
                let _ = child.kill();
                panic!("{name}: SIG{signal} did not end the run");
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        drop(stdin);
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert!(left.is_empty(), "{name} SIG{signal}: left {left:?}");
        assert_eq!(status.code(), Some(128 + number), "{name}: {status:?}");
    }
}

/// An input that fails after some events: no file of the output's name is
/// left, an existing one keeps its bytes, and no temporary file remains.
#[test]
fn a_failed_run_leaves_no_output_and_an_old_one_untouched() {
    let dir = tempdir();
    let good = production_lhe(5, &[]);
    let cut = file(dir.path(), "cut.lhe", &good[..good.len() - 300]);
    let bad = file(dir.path(), "bad.lhe", production_lhe(5, &[4]));
    let c = path_str(&cut);
    for name in ["new.hepmc3", "new.hepmc2.gz", "old.hepmc2", "old.lhe.gz"] {
        let out = dir.path().join(name);
        let o = path_str(&out);
        let runs: Vec<(&str, Vec<&str>, i32)> = vec![
            (CONVERT, vec![c, o], 2),
            (MERGE, vec![c, "--efrac", "0.5", "-o", o], 2),
            (MERGE, vec![path_str(&bad), "--efrac", "0.5", "-o", o], 3),
            (
                MERGE,
                vec![c, "--efrac", "0.5", "--threads", "2", "-o", o],
                2,
            ),
            (
                MERGE,
                vec![path_str(&bad), "--efrac", "0.5", "--threads", "2", "-o", o],
                3,
            ),
        ];
        for (program, args, code) in runs {
            let old = format!("an older {name}, to keep\n");
            if name.starts_with("old") {
                std::fs::write(&out, &old).unwrap();
            }
            let r = run(program, &args);
            assert_eq!(r.code, Some(code), "{name} {args:?}: {}", r.stderr);
            if name.starts_with("old") {
                assert_eq!(
                    std::fs::read_to_string(&out).unwrap(),
                    old,
                    "{name} {args:?}"
                );
            } else {
                assert!(!out.exists(), "{name} {args:?}: a partial output was left");
            }
            assert!(part_files(dir.path()).is_empty(), "{name} {args:?}");
        }
    }
}

#[test]
fn a_full_disk_is_a_clear_error_and_exit_4() {
    if !Path::new("/dev/full").exists() {
        eprintln!("no /dev/full, skipping");
        return;
    }
    let dir = tempdir();
    let prod = file(dir.path(), "prod.lhe", production_lhe(3, &[]));
    let p = path_str(&prod);
    let cases: Vec<(&str, Vec<&str>)> = vec![
        (CONVERT, vec![p, "/dev/full", "--to", "hepmc2"]),
        (CONVERT, vec![p, "/dev/full", "--to", "lhe", "--gzip"]),
        (
            MERGE,
            vec![p, "--efrac", "0.5", "-o", "/dev/full", "--format", "hepmc2"],
        ),
        (
            MERGE,
            vec![
                p,
                "--efrac",
                "0.5",
                "-o",
                "/dev/full",
                "--format",
                "hepmc3",
                "--threads",
                "2",
            ],
        ),
    ];
    for (program, args) in cases {
        let r = run(program, &args);
        assert_eq!(r.code, Some(4), "{args:?}: {}", r.stderr);
        let line = r.stderr.lines().last().unwrap_or("");
        assert!(
            line.starts_with(&format!("{}: error: ", name_of(program))),
            "{args:?}: {}",
            r.stderr
        );
        assert!(
            line.contains("/dev/full: No space left on device"),
            "{args:?}: {}",
            r.stderr
        );
    }
}

/// Standard error that cannot be written (`2>/dev/full`) changes no exit code: a finished
/// run is 0, bad input 2, a usage error 1 (eprintln! panicked with 101 in all of them).
#[test]
fn an_unwritable_standard_error_changes_no_exit_code() {
    if !Path::new("/dev/full").exists() {
        eprintln!("no /dev/full, skipping");
        return;
    }
    let dir = tempdir();
    let text = production_lhe(3, &[]);
    let prod = file(dir.path(), "prod.lhe", &text);
    let cut = file(dir.path(), "cut.lhe", &text[..text.len() - 200]);
    let (p, c) = (path_str(&prod), path_str(&cut));
    let out = dir.path().join("out.hepmc2");
    let o = path_str(&out);
    let cases: Vec<(&str, Vec<&str>, i32)> = vec![
        (CONVERT, vec![p, o], 0),
        (CONVERT, vec![c, o], 2),
        (CONVERT, vec![p], 1),
        (MERGE, vec![p, "--efrac", "0.5", "-o", o], 0),
        (
            MERGE,
            vec![p, "--efrac", "0.5", "--threads", "2", "-o", o],
            0,
        ),
        (MERGE, vec![c, "--efrac", "0.5", "-o", o], 2),
        (MERGE, vec![p, "--efrac", "2", "-o", o], 1),
    ];
    for (program, args, code) in cases {
        let _ = std::fs::remove_file(&out);
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let status = Command::new(program)
            .args(&args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(full)
            .status()
            .unwrap();
        assert_eq!(status.code(), Some(code), "{} {args:?}", name_of(program));
        assert_eq!(out.exists(), code == 0, "{} {args:?}", name_of(program));
    }
}

/// Run to the end and return the peak resident memory in kB (VmHWM, sampled from /proc
/// while the child runs: it only grows, so the last sample is the peak once the run has
/// gone past it); `None` where /proc does not give it.
fn peak_rss_kb(program: &str, args: &[&str]) -> Option<u64> {
    let mut child = Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn");
    let status = format!("/proc/{}/status", child.id());
    let mut peak = None;
    while child.try_wait().expect("wait").is_none() {
        let hwm = std::fs::read_to_string(&status).ok().and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        });
        peak = hwm.or(peak);
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(child.wait().unwrap().success(), "{args:?}");
    peak
}

/// `--recycle-jets` keeps jets events in memory only up to JETS_CACHE_PARTICLES (about
/// 30 MB): a jets file of 400 events (312 000 particles, 43 MB of HepMC2) took 60 MB more
/// than the same run without recycling; now at most the cache's 30 MB.
#[test]
fn recycled_jets_use_bounded_memory() {
    if !Path::new("/proc/self/status").exists() {
        eprintln!("no /proc: memory not measured");
        return;
    }
    let dir = tempdir();
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures");
    let mut text = String::new();
    flate2::read::MultiGzDecoder::new(
        std::fs::File::open(fixtures.join("scalar_m2000_gg.hepmc2.gz")).unwrap(),
    )
    .read_to_string(&mut text)
    .unwrap();
    let first = text.find("\nE ").unwrap() + 1;
    let end = text.find("HepMC::IO_GenEvent-END").unwrap();
    let mut jets = String::with_capacity(8 * text.len());
    jets.push_str(&text[..first]);
    for _ in 0..8 {
        jets.push_str(&text[first..end]); // 8 x 50 events
    }
    jets.push_str(&text[end..]);
    let jets = file(dir.path(), "jets.hepmc2", jets);
    let prod = fixtures.join("quirk_pairs_m1000.lhe");
    let base = [
        path_str(&prod),
        "--jets",
        path_str(&jets),
        "--efrac",
        "0.01",
        "-n",
        "400",
        "-q",
        "-o",
        "/dev/null",
    ];
    let Some(plain) = peak_rss_kb(MERGE, &base) else {
        eprintln!("no VmHWM in /proc: memory not measured");
        return;
    };
    let recycled = peak_rss_kb(MERGE, &[&base[..], &["--recycle-jets"]].concat()).unwrap();
    let extra_mb = recycled.saturating_sub(plain) as f64 / 1024.0;
    assert!(
        extra_mb < 40.0,
        "--recycle-jets took {extra_mb:.1} MB more ({recycled} kB against {plain} kB)"
    );
}

/// Read a little of a child's standard output, close the pipe, and return
/// its exit code and standard error.
fn read_a_little_then_close(mut child: Child) -> (Option<i32>, String) {
    let mut stdout = child.stdout.take().unwrap();
    let mut buf = [0u8; 100];
    stdout.read_exact(&mut buf).expect("the first 100 bytes");
    drop(stdout);
    let status = child.wait().unwrap();
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    (status.code(), err)
}

#[test]
fn a_closed_pipe_ends_quietly_with_status_0() {
    let dir = tempdir();
    // About 8 MB of HepMC2 (1.2 MB gzipped HepMC3) from convert, 8 MB from merge: far
    // more than the pipe and the output buffers hold, so writes after the close fail.
    // Without -q a run that went to its end would print its summary: an empty
    // standard error shows the run was cut by the closed pipe, and ended quietly.
    let big = file(dir.path(), "big.lhe", production_lhe(12_000, &[]));
    let prod = file(dir.path(), "prod.lhe", production_lhe(40, &[]));
    let (b, p) = (path_str(&big), path_str(&prod));
    let cases: Vec<(&str, Vec<&str>)> = vec![
        (CONVERT, vec![b, "-", "-q"]),
        (CONVERT, vec![b, "-"]),
        (CONVERT, vec![b, "-", "--to", "hepmc3", "--gzip"]),
        (CONVERT, vec![b, "-", "--threads", "2"]),
        (CONVERT, vec![b, "-", "--threads", "3", "--gzip"]),
        (MERGE, vec![p, "--efrac", "0.5", "-q"]),
        (MERGE, vec![p, "--efrac", "0.5"]),
        (MERGE, vec![p, "--efrac", "0.5", "--threads", "2"]),
    ];
    for (program, args) in cases {
        let child = Command::new(program)
            .args(&args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn");
        let (code, err) = read_a_little_then_close(child);
        assert_eq!(code, Some(0), "{args:?}: {err}");
        if program == CONVERT {
            assert_eq!(err, "", "{args:?}");
        } else {
            // quirk-merge notes what it detected before the first event is written;
            // nothing else: no error, no summary.
            let note = "quirk-merge: quirk pair 8/-8 with m = 1000.0000 GeV (detected); scalar mass 2000.0000 GeV (unshowered g g)\n";
            let quiet = args.contains(&"-q");
            assert_eq!(err, if quiet { "" } else { note }, "{args:?}");
        }
    }
}

/// `--info` (text and JSON) writes its description like every other output: a reader that
/// went away ends the run quietly with status 0, a full disk is an I/O error (exit 4).
#[test]
fn convert_info_ends_quietly_on_a_closed_pipe_and_fails_on_a_full_disk() {
    let dir = tempdir();
    let prod = file(dir.path(), "prod.lhe", production_lhe(40, &[]));
    let p = path_str(&prod);
    for args in [vec!["--info", p, p], vec!["--info", "--json", p, p]] {
        let mut child = Command::new(CONVERT)
            .args(&args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn");
        drop(child.stdout.take()); // the reader goes away before anything is written
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
        assert_eq!(err, "", "{args:?}");
        if !Path::new("/dev/full").exists() {
            continue;
        }
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let out = Command::new(CONVERT)
            .args(&args)
            .stdin(Stdio::null())
            .stdout(full)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(4), "{args:?}: {err}");
        assert_eq!(
            err, "quirk-convert: error: -: No space left on device (os error 28)\n",
            "{args:?}"
        );
    }
}

/// A generator that writes its first line alone and the rest a little later
/// (as MadGraph's `<?xml ...?>` line or HepMC's leading blank line may come):
/// both binaries still recognise the format on standard input.
#[test]
fn standard_input_that_starts_slowly_is_recognised() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    let dir = tempdir();
    let lhe = format!("<?xml version=\"1.0\"?>\n{}", production_lhe(3, &[]));
    // A blank first line; a HepMC2 file whose first line says "HepMC::Version 3.x"
    // (HepMC3's HepMC2 writer): alone, that line reads as HepMC3.
    let blank = std::fs::read_to_string(corpus.join("hepmc3-tests/inputConvert1.hepmc")).unwrap();
    assert!(blank.starts_with('\n'));
    let version3 = std::fs::read_to_string(corpus.join("hepmc3-tests/inputIO1.hepmc")).unwrap();
    assert!(version3.starts_with("HepMC::Version 3"));
    let cases: Vec<(&str, &str, String, usize)> = vec![
        (CONVERT, "conv.hepmc3", lhe.clone(), 3),
        (CONVERT, "blank.hepmc3", blank, 6),
        (CONVERT, "version3.hepmc3", version3, 100),
        (MERGE, "merged.hepmc2", lhe, 3),
    ];
    for (program, name, text, events) in cases {
        let out = dir.path().join(name);
        let o = path_str(&out);
        let args: Vec<&str> = if program == CONVERT {
            vec!["-", o, "-q"]
        } else {
            vec!["-", "--efrac", "0.3", "-q", "-o", o]
        };
        let mut child = Command::new(program)
            .args(&args)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn");
        let mut stdin = child.stdin.take().unwrap();
        let first = text.find('\n').unwrap() + 1;
        stdin.write_all(&text.as_bytes()[..first]).unwrap();
        stdin.flush().unwrap();
        std::thread::sleep(Duration::from_millis(300));
        stdin.write_all(&text.as_bytes()[first..]).unwrap();
        drop(stdin);
        let status = child.wait().unwrap();
        let mut err = String::new();
        child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut err)
            .unwrap();
        assert!(status.success(), "{name}: {err}");
        assert_eq!(read_events(&out).len(), events, "{name}");
    }
}

/// Production events whose quirk momenta are not finite, not time-like or
/// overflow are events that cannot be merged: exit 3 naming the event, or a
/// listed skip with --skip-bad.
#[test]
fn merge_refuses_quirks_with_impossible_momenta() {
    let dir = tempdir();
    let good = production_lhe(3, &[]);
    // The quirk line of event 2: "8 1 1 2 501 0 px py pz E m 0 9" (px: field 6, E: field 9).
    let quirk_line = good
        .lines()
        .filter(|l| l.starts_with("8 1 1 2"))
        .nth(1)
        .unwrap();
    let f: Vec<&str> = quirk_line.split(' ').collect();
    let with = |px: &str, e: &str| {
        let mut g = f.clone();
        g[6] = px;
        g[9] = e;
        good.replace(quirk_line, &g.join(" "))
    };
    let cases = [
        (
            "nan.lhe",
            with("nan", f[9]),
            "quirk momenta are not finite".to_string(),
        ),
        (
            "inf.lhe",
            with(f[6], "inf"),
            "quirk momenta are not finite".to_string(),
        ),
        (
            "spacelike.lhe",
            with(f[6], "10"),
            "the quirk momenta are not those of massive particles (invariant masses".to_string(),
        ),
        (
            "backwards.lhe",
            with(f[6], &format!("-{}", f[9])),
            "the quirk momenta are not those of massive particles (invariant masses".to_string(),
        ),
        (
            "overflow.lhe",
            with(f[6], "1e300"),
            "the quirk momenta are not those of massive particles (invariant masses".to_string(),
        ),
    ];
    for (name, text, says) in cases {
        let input = file(dir.path(), name, &text);
        let i = path_str(&input);
        let out = dir.path().join(format!("{name}.hepmc2"));
        let o = path_str(&out);
        let r = run(MERGE, &[i, "--efrac", "0.5", "-o", o]);
        assert_eq!(r.code, Some(3), "{name}: {}", r.stderr);
        let context = format!("quirk-merge: error: {i} (event 2, number 2): {says}");
        assert!(r.stderr.contains(&context), "{name}: {}", r.stderr);
        assert!(!out.exists());
        let r = run(MERGE, &[i, "--efrac", "0.5", "--skip-bad", "-o", o]);
        assert_eq!(r.code, Some(0), "{name}: {}", r.stderr);
        assert!(
            r.stderr.contains("events: 3 in, 2 out, 1 skipped\n"),
            "{}",
            r.stderr
        );
        let listed = format!("  skipped event 2: {i} (event 2, number 2): {says}");
        assert!(r.stderr.contains(&listed), "{name}: {}", r.stderr);
        assert_eq!(read_events(&out).len(), 2);
    }
}

/// A jets event whose scalar or decay products carry NaN: the event cannot be
/// merged (before, NaN reached the output and the conservation check missed it).
#[test]
fn merge_refuses_jets_events_with_non_finite_momenta() {
    let dir = tempdir();
    let prod = file(dir.path(), "prod.lhe", production_lhe(3, &[]));
    let jets = |scalar_e: &str, daughter_px: &str| {
        let mut t = String::from("HepMC::Version 3.02.06\nHepMC::Asciiv3-START_EVENT_LISTING\n");
        for i in 1..=3 {
            t.push_str(&format!(
                "E {i} 3 6\nU GEV MM\nP 1 0 2212 0 0 6500 6500 0.938 4\nP 2 0 2212 0 0 -6500 6500 0.938 4\n\
                 V -1 0 [1,2]\nP 3 -1 35 0 0 0 {} 2000 2\nV -2 0 [3]\n\
                 P 4 -2 21 {} 0 1000 1000 0 2\nP 5 -2 21 0 0 -1000 1000 0 1\nP 6 4 211 0 0 1000 1000 0.1396 1\n",
                if i == 2 { scalar_e } else { "2000" },
                if i == 2 { daughter_px } else { "0" },
            ));
        }
        t.push_str("HepMC::Asciiv3-END_EVENT_LISTING\n");
        t
    };
    let cases = [
        ("ok.hepmc3", jets("2000", "0"), None),
        ("scalar_nan.hepmc3", jets("nan", "0"), Some("the scalar's momentum (0, 0, 0, NaN) GeV is not that of a massive particle")),
        ("daughter_nan.hepmc3", jets("2000", "nan"), Some("a vertex of the merged decay tree has a non-finite four-momentum (from the jets event)")),
        ("daughter_inf.hepmc3", jets("2000", "inf"), Some("a vertex of the merged decay tree has a non-finite four-momentum (from the jets event)")),
    ];
    for (name, text, says) in cases {
        let j = file(dir.path(), name, &text);
        let out = dir.path().join(format!("{name}.out.hepmc2"));
        let r = run(
            MERGE,
            &[
                path_str(&prod),
                "--efrac",
                "0.5",
                "--jets",
                path_str(&j),
                "-o",
                path_str(&out),
            ],
        );
        match says {
            None => {
                assert_eq!(r.code, Some(0), "{name}: {}", r.stderr);
                let text = std::fs::read_to_string(&out).unwrap();
                assert!(!text.contains("nan") && !text.contains("inf"), "{name}");
            }
            Some(says) => {
                assert_eq!(r.code, Some(3), "{name}: {}", r.stderr);
                let line = format!("(event 2, number 2): {says}");
                assert!(r.stderr.contains(&line), "{name}: {}", r.stderr);
                assert!(!out.exists());
            }
        }
    }
}

/// An output that is one of the inputs (by name, `./`, a symlink or a hard link) is a usage
/// error before anything is written: on success it would have replaced the input. Standard
/// output and devices given as both are not refused.
#[test]
fn an_output_that_is_an_input_is_refused_and_the_input_kept() {
    let dir = tempdir();
    let text = production_lhe(4, &[]);
    let input = file(dir.path(), "in.lhe", &text);
    let jets = std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/scalar_m2000_gg.hepmc2.gz"),
    )
    .unwrap();
    let jets_file = file(dir.path(), "jets.hepmc2.gz", &jets);
    let link = dir.path().join("link.hepmc2");
    std::os::unix::fs::symlink(&input, &link).unwrap();
    let hard = dir.path().join("hard.lhe");
    std::fs::hard_link(&input, &hard).unwrap();
    let dotted = format!("{}/./in.lhe", path_str(dir.path()));
    let (i, j) = (path_str(&input), path_str(&jets_file));
    let cases: Vec<(&str, Vec<&str>, &str, &str)> = vec![
        (CONVERT, vec![i, i, "--to", "hepmc2"], i, i),
        (CONVERT, vec![i, path_str(&link)], path_str(&link), i),
        (CONVERT, vec![j, i, &dotted], &dotted, i),
        (CONVERT, vec![path_str(&hard), i], i, path_str(&hard)),
        (MERGE, vec![i, "--efrac", "0.5", "-o", i], i, i),
        (MERGE, vec![i, "--efrac", "0.5", "--jets", j, "-o", j], j, j),
    ];
    for (program, args, output, input_named) in &cases {
        let r = run(program, args);
        assert_eq!(r.code, Some(1), "{args:?}: {}", r.stderr);
        let says = format!(
            "{}: error: the output '{output}' is the input '{input_named}'; write to another file",
            name_of(program)
        );
        assert!(r.stderr.contains(&says), "{args:?}: {}", r.stderr);
        assert_eq!(std::fs::read_to_string(&input).unwrap(), text, "{args:?}");
        assert_eq!(std::fs::read(&jets_file).unwrap(), jets, "{args:?}");
        assert!(std::fs::symlink_metadata(&link).unwrap().is_symlink());
        assert!(part_files(dir.path()).is_empty(), "{args:?}");
    }
    // Special files are no inputs that an output could replace.
    let r = run(CONVERT, &[i, "/dev/null", "-q", "--to", "hepmc3"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let r = run(CONVERT, &["/dev/null", "/dev/null", "--to", "hepmc3"]);
    assert!(!r.stderr.contains("is the input"), "{}", r.stderr);
    let out = dir.path().join("out.hepmc3");
    let r = run(CONVERT, &[i, path_str(&out), "-q"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(read_events(&out).len(), 4);
}

/// A HepMC3 jets file of events (number, scalar id, scalar mass, bad): a scalar at rest
/// decaying to two gluons, one of which splits again; in a `bad` event the last vertex
/// (-3) also takes particle 4, a gluon from outside the scalar's tree.
fn jets_hepmc3(events: &[(i64, i32, f64, bool)]) -> String {
    let mut t = String::from("HepMC::Version 3.02.06\nHepMC::Asciiv3-START_EVENT_LISTING\n");
    for &(number, id, ms, bad) in events {
        let h = ms / 2.0;
        t.push_str(&format!(
            "E {number} 3 7\nU GEV MM\nP 1 0 2212 0 0 6500 6500 0.938 4\nP 2 0 2212 0 0 -6500 6500 0.938 4\n\
             V -1 0 [1,2]\nP 3 -1 {id} 0 0 0 {ms:?} {ms:?} 2\nP 4 -1 21 0 0 10 10 0 {}\nV -2 0 [3]\n\
             P 5 -2 21 0 0 {h:?} {h:?} 0 2\nP 6 -2 21 0 0 {:?} {h:?} 0 1\nV -3 0 [{}]\n\
             P 7 -3 21 0 0 {h:?} {h:?} 0 1\n",
            if bad { 2 } else { 1 },
            -h,
            if bad { "4,5" } else { "5" },
        ));
    }
    t.push_str("HepMC::Asciiv3-END_EVENT_LISTING\n");
    t
}

/// An error in a jets event names the jets file and the jets event (its position in
/// the jets file and its number, which differ from the production event's under
/// --recycle-jets and --skip) and the vertex id as the file writes it (-3).
#[test]
fn a_jets_event_error_names_the_jets_file_and_event() {
    let dir = tempdir();
    let prod = file(dir.path(), "prod.lhe", production_lhe(6, &[]));
    let jets = file(
        dir.path(),
        "jets.hepmc3",
        jets_hepmc3(&[
            (101, 35, 2000.0, false),
            (102, 35, 2000.0, true),
            (103, 35, 2000.0, false),
        ]),
    );
    let (p, j) = (path_str(&prod), path_str(&jets));
    let out = dir.path().join("out.hepmc2");
    let o = path_str(&out);
    // --skip 3: production event 5 (position 4) takes jets event 4 mod 3 + 1 = 2
    let says = format!(
        "{p} (event 5, number 5), jets event from {j} (event 2, number 102): the scalar's decay tree is not self-contained: vertex -3 also takes particle 4 from outside the tree"
    );
    let base = [
        p,
        "--efrac",
        "0.5",
        "--jets",
        j,
        "--recycle-jets",
        "--skip",
        "3",
        "-o",
        o,
    ];
    for threads in ["1", "2"] {
        let mut args = base.to_vec();
        args.extend(["--threads", threads]);
        let r = run(MERGE, &args);
        assert_eq!(r.code, Some(3), "{}", r.stderr);
        assert!(
            r.stderr.contains(&format!("quirk-merge: error: {says}\n")),
            "{}",
            r.stderr
        );
        args.push("--skip-bad");
        let r = run(MERGE, &args);
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        assert!(
            r.stderr.contains("events: 3 in, 2 out, 1 skipped\n")
                && r.stderr.contains(&format!("  skipped event 5: {says}\n")),
            "{}",
            r.stderr
        );
    }
}

/// A jets file with fewer events than the production file (without --recycle-jets) is bad
/// input, exit 2 (it was a usage error, exit 1): the message names the jets file, its number
/// of events and the production event left without one, and gives the way out. A jets file
/// with no event at all, likewise. The same on one thread and on two.
#[test]
fn a_jets_file_that_runs_out_is_bad_input_naming_both_files() {
    let dir = tempdir();
    let prod = file(dir.path(), "prod.lhe", production_lhe(6, &[]));
    let good = (101, 35, 2000.0, false);
    let jets = file(dir.path(), "jets.hepmc3", jets_hepmc3(&[good, good, good]));
    let none = file(dir.path(), "none.hepmc3", jets_hepmc3(&[]));
    let (p, j, n) = (path_str(&prod), path_str(&jets), path_str(&none));
    let out = dir.path().join("out.hepmc2");
    let o = path_str(&out);
    let cases = [
        (
            j,
            format!("{j}: the jets file ran out: it has 3 events, and production event {p} (event 4, number 4) needs jets event 4; give --recycle-jets to reuse the jets events, or a jets file with more events"),
        ),
        (
            n,
            format!("{n}: the jets file holds no events, and production event {p} (event 1, number 1) needs one"),
        ),
    ];
    for (jets, says) in &cases {
        let mut first: Option<String> = None;
        for threads in ["1", "2"] {
            let r = run(
                MERGE,
                &[
                    p,
                    "--efrac",
                    "0.5",
                    "--jets",
                    jets,
                    "--threads",
                    threads,
                    "-o",
                    o,
                ],
            );
            assert_eq!(r.code, Some(2), "--threads {threads}: {}", r.stderr);
            let last = r.stderr.lines().last().unwrap_or("");
            assert_eq!(
                last,
                format!("quirk-merge: error: {says}"),
                "--threads {threads}"
            );
            assert!(!out.exists(), "--threads {threads}: output left");
            // the same messages: the detection the events before announce, then the error
            match &first {
                None => first = Some(r.stderr),
                Some(f) => assert_eq!(&r.stderr, f, "--threads {threads}"),
            }
        }
    }
    // recycled, the three jets events serve all six
    let r = run(
        MERGE,
        &[
            p,
            "--efrac",
            "0.5",
            "--jets",
            j,
            "--recycle-jets",
            "-q",
            "-o",
            o,
        ],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(read_events(&out).len(), 6);
}

/// A jets scalar heavier than E_frac E_kin allows (2080 GeV for 2m = 2000, E_kin
/// 200-280 GeV, E_frac = 1): the pions get M - M_scalar, no particle has negative
/// energy, the summary counts the events, --strict refuses them naming both events; a
/// pair lighter than the scalar cannot be merged (an error for the event).
#[test]
fn merge_with_a_heavy_jets_scalar_reduces_the_pion_budget() {
    let dir = tempdir();
    let prod = file(dir.path(), "prod.lhe", production_lhe(3, &[]));
    let heavy = file(
        dir.path(),
        "heavy.hepmc3",
        jets_hepmc3(&[
            (101, 35, 2080.0, false),
            (102, 35, 2080.0, false),
            (103, 35, 2080.0, false),
        ]),
    );
    let (p, j) = (path_str(&prod), path_str(&heavy));
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("heavy{threads}.hepmc2"));
        let r = run(
            MERGE,
            &[
                p,
                "--efrac",
                "1",
                "--jets",
                j,
                "--threads",
                threads,
                "-o",
                path_str(&out),
            ],
        );
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        assert!(
            r.stderr.contains(
                "warning: 3 events had a jets scalar heavier than M - E_frac E_kin: their pion budget was reduced to M - M_scalar"
            ) && r.stderr.contains("id 35, m = 2080.0000 GeV")
                && !r.stderr.contains("mass is not 2m"),
            "{}",
            r.stderr
        );
        let events = read_events(&out);
        assert_eq!(events.len(), 3);
        for ev in &events {
            for q in &ev.particles {
                assert!(q.momentum.e >= 0.0, "{q:?}");
                assert_ne!(q.pdg_id, 4_900_021, "no energy is left for it");
            }
        }
        outputs.push(std::fs::read(&out).unwrap());
    }
    assert_eq!(outputs[0], outputs[1], "--threads changes the output");
    let out = dir.path().join("strict.hepmc2");
    let o = path_str(&out);
    let r = run(
        MERGE,
        &[p, "--efrac", "1", "--jets", j, "--strict", "-o", o],
    );
    assert_eq!(r.code, Some(3), "{}", r.stderr);
    assert!(
        r.stderr.contains(&format!(
            "quirk-merge: error: {p} (event 1, number 1), jets event from {j} (event 1, number 101): the jets scalar (id 35, m = 2080.0000 GeV) leaves M - M_scalar = 120.0000 GeV, less than the pion budget E_frac E_kin = 200.0000 GeV"
        )),
        "{}",
        r.stderr
    );
    assert!(!out.exists());
    // E_frac = 0.5 leaves room: nothing reduced, --strict passes
    let r = run(
        MERGE,
        &[p, "--efrac", "0.5", "--jets", j, "--strict", "-o", o],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(!r.stderr.contains("warning"), "{}", r.stderr);
    // a scalar of 2250 GeV: the pairs of M = 2200 and 2240 GeV cannot decay into it
    let heavier = file(
        dir.path(),
        "heavier.hepmc3",
        jets_hepmc3(&[
            (101, 35, 2250.0, false),
            (102, 35, 2250.0, false),
            (103, 35, 2250.0, false),
        ]),
    );
    let h = path_str(&heavier);
    let r = run(MERGE, &[p, "--efrac", "0.5", "--jets", h, "-o", o]);
    assert_eq!(r.code, Some(3), "{}", r.stderr);
    assert!(
        r.stderr.contains(&format!(
            "quirk-merge: error: {p} (event 1, number 1), jets event from {h} (event 1, number 101): the quirk pair's invariant mass M = "
        )) && r.stderr.contains("is below the scalar's mass 2250 GeV"),
        "{}",
        r.stderr
    );
    let r = run(
        MERGE,
        &[p, "--efrac", "0.5", "--jets", h, "--skip-bad", "-o", o],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(
        r.stderr.contains("events: 3 in, 1 out, 2 skipped\n")
            && r.stderr.contains(
                "warning: 1 events had a jets scalar whose mass is not 2m within the tolerance (--mass-tolerance); the furthest off, production event 3, jets event 3 (number 103): id 35, m = 2250.0000 GeV, against 2m = 2000.0000 GeV (+12.50%)\n"
            ),
        "{}",
        r.stderr
    );
}

/// A jets file without a heavy scalar (a QCD sample: only hadrons decay) is refused
/// when the scalar is detected; with --scalar-pid the particle is taken and the
/// mass warning says which one and by how much it is off.
#[test]
fn a_jets_file_without_a_scalar_is_refused_or_named_in_the_warning() {
    let dir = tempdir();
    let prod = file(dir.path(), "prod.lhe", production_lhe(2, &[]));
    let qcd = file(
        dir.path(),
        "qcd.hepmc3",
        jets_hepmc3(&[(7, 310, 1.6, false), (8, 310, 1.6, false)]),
    );
    let (p, j) = (path_str(&prod), path_str(&qcd));
    let out = dir.path().join("out.hepmc2");
    let o = path_str(&out);
    let r = run(MERGE, &[p, "--efrac", "0.5", "--jets", j, "-o", o]);
    assert_eq!(r.code, Some(3), "{}", r.stderr);
    assert!(
        r.stderr.contains(&format!(
            "quirk-merge: error: {p} (event 1, number 1), jets event from {j} (event 1, number 7): no decaying neutral heavy particle other than partons and hadrons"
        )),
        "{}",
        r.stderr
    );
    let r = run(
        MERGE,
        &[
            p,
            "--efrac",
            "0.5",
            "--jets",
            j,
            "--scalar-pid",
            "310",
            "-o",
            o,
        ],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(
        r.stderr.contains("scalar mass 1.6000 GeV (id 310 in the jets file)")
            && r.stderr.contains(
                "warning: 2 events had a jets scalar whose mass is not 2m within the tolerance (--mass-tolerance); the furthest off, production event 1, jets event 1 (number 7): id 310, m = 1.6000 GeV, against 2m = 2000.0000 GeV (-99.92%): is the jets file a sample of the 2m scalar?\n"
            ),
        "{}",
        r.stderr
    );
}

/// `--threads 0` takes one thread per CPU this process may use (as `xz -T0`
/// and `zstd -T0`), and the bytes are those of one thread.
#[test]
fn threads_0_takes_every_cpu_and_writes_the_bytes_of_one_thread() {
    assert_eq!(
        quirk_merge::cli::threads(0),
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    assert_eq!(quirk_merge::cli::threads(3), 3);
    assert_eq!(
        quirk_merge::cli::threads(u64::MAX),
        quirk_merge::cli::MAX_THREADS
    );
    let dir = tempdir();
    let prod = file(dir.path(), "prod.lhe", production_lhe(40, &[]));
    let mut merged = Vec::new();
    for threads in ["1", "0"] {
        let out = dir.path().join(format!("merged{threads}.hepmc3"));
        let args = [path_str(&prod), "--efrac", "0.3", "--format", "hepmc3"];
        let r = run(
            MERGE,
            &[&args[..], &["--threads", threads, "-o", path_str(&out)]].concat(),
        );
        assert_eq!(r.code, Some(0), "--threads {threads}: {}", r.stderr);
        merged.push(std::fs::read(&out).unwrap());
    }
    assert!(
        merged[0] == merged[1],
        "quirk-merge --threads 0: bytes differ"
    );
    let mut converted = Vec::new();
    for threads in ["1", "0"] {
        let out = dir.path().join(format!("converted{threads}.hepmc2"));
        let input = dir.path().join("merged1.hepmc3");
        let r = run(
            CONVERT,
            &[
                path_str(&input),
                path_str(&out),
                "--to",
                "hepmc2",
                "--threads",
                threads,
            ],
        );
        assert_eq!(r.code, Some(0), "--threads {threads}: {}", r.stderr);
        converted.push(std::fs::read(&out).unwrap());
    }
    assert!(
        converted[0] == converted[1],
        "quirk-convert --threads 0: bytes differ"
    );
}
