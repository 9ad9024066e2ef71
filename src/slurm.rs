//! `drillsweep slurm`: a sweep as a SLURM job array (one task per shard) plus a merge
//! job that depends on it (`afterok`). drillsweep has no scheduler of its own: it
//! writes two sbatch scripts and, with `--submit`, hands them to `sbatch`.
//!
//! Every path in the scripts is absolute (the executable, the spec, the working
//! directory the spec's relative `[output].path` is resolved against, the logs), so
//! the jobs behave the same wherever SLURM starts them.

use crate::error::{CliError, Result};
use drillsweep_sweep::io::AtomicFile;
use drillsweep_sweep::plan::Study;
use drillsweep_sweep::shard::dataset_dir;
use drillsweep_sweep::spec::SpecError;
use drillsweep_sweep::Error;
use std::path::{Path, PathBuf};

/// The scheduling choices of `drillsweep slurm`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SlurmOptions {
    /// Number of shards = array tasks (`--shards`).
    pub shards: u64,
    /// `--partition`, if any.
    pub partition: Option<String>,
    /// `--time` (`HH:MM:SS`), if any.
    pub time: Option<String>,
    /// CPUs per task (`--cpus`); each task runs with that many threads.
    pub cpus: u32,
}

/// Everything the scripts need to know, with absolute paths.
#[derive(Debug, Clone)]
pub struct Job {
    /// The drillsweep executable the tasks run.
    pub exe: PathBuf,
    /// The spec.
    pub spec: PathBuf,
    /// The directory the jobs run in (the spec's relative output path is resolved there).
    pub workdir: PathBuf,
    /// The whole-run output path (`[output].path`, absolute).
    pub output: PathBuf,
    /// Points in the grid.
    pub points: u64,
    /// The scheduling choices.
    pub options: SlurmOptions,
    /// The rig and `--set` flags every task runs with (a rig's path absolute).
    pub flags: Vec<String>,
}

/// The two scripts and where they go.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Scripts {
    /// The array job's script: `<output dir>/<stem>.slurm.sh`.
    pub array_path: PathBuf,
    /// Its text.
    pub array: String,
    /// The merge job's script: `<output dir>/<stem>.merge.slurm.sh`.
    pub merge_path: PathBuf,
    /// Its text.
    pub merge: String,
    /// The directory of shard files.
    pub dataset: PathBuf,
    /// The merged file.
    pub merged: PathBuf,
}

/// Checks `--time`: `HH:MM:SS` (hours may have more digits), minutes and seconds
/// below 60, not zero.
pub fn validate_time(t: &str) -> Result<()> {
    let bad = |rule: &str| CliError::flag("--time", t, rule);
    let parts: Vec<&str> = t.split(':').collect();
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    if parts.len() != 3
        || !parts.iter().all(|p| digits(p))
        || parts[1].len() != 2
        || parts[2].len() != 2
    {
        return Err(bad("expected HH:MM:SS, e.g. 01:30:00"));
    }
    let n: Vec<u64> = parts
        .iter()
        .map(|p| p.parse().unwrap_or(u64::MAX))
        .collect();
    if n[1] >= 60 || n[2] >= 60 {
        return Err(bad("minutes and seconds must be below 60 (HH:MM:SS)"));
    }
    if n.iter().all(|&x| x == 0) {
        return Err(bad("the time limit must be longer than 00:00:00"));
    }
    Ok(())
}

/// Checks every option against the plan's grid.
pub fn validate(options: &SlurmOptions, points: u64) -> Result<()> {
    if options.shards == 0 {
        return Err(CliError::flag("--shards", "0", "must be >= 1"));
    }
    if options.shards > points {
        return Err(CliError::flag("--shards", options.shards, format!("must not exceed the grid's {points} points (a shard without points is a wasted task)")));
    }
    if options.cpus == 0 {
        return Err(CliError::flag("--cpus", "0", "must be >= 1"));
    }
    if let Some(t) = &options.time {
        validate_time(t)?;
    }
    if let Some(p) = &options.partition {
        if p.is_empty()
            || !p
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b"_-.".contains(&b))
        {
            return Err(CliError::flag(
                "--partition",
                p,
                "must be a partition name: letters, digits, '_', '-', '.'",
            ));
        }
    }
    Ok(())
}

/// Quotes `s` for a POSIX shell.
pub fn sh_quote(s: &str) -> String {
    if !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"/._-+=:,@".contains(&b))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

fn sh_path(p: &Path) -> String {
    sh_quote(&p.to_string_lossy())
}

/// `#SBATCH` lines are not shell words: a path there must not need quoting, and `%`
/// would be read as a filename pattern.
fn directive_path(j: &Job, p: &Path, pattern: &str) -> Result<String> {
    let s = p.to_string_lossy().into_owned();
    if s.chars()
        .any(|c| c.is_whitespace() || "%'\"\\$`".contains(c))
    {
        return Err(CliError::Sweep(Error::spec(
            j.spec.display(),
            SpecError {
                location: None,
                message: format!(
                "`output.path` gives the job log {s:?}, which an #SBATCH line cannot carry: \
                 the working directory and [output].path must not contain whitespace, quotes, '\\', '$', '`' or '%'"
                ),
            },
        )));
    }
    Ok(s + pattern)
}

/// Builds the job from a plan: `spec`, the plan's relative output path and its rig are
/// made absolute against `cwd`.
pub fn job(
    plan: &Study,
    spec: &Path,
    exe: &Path,
    cwd: &Path,
    options: SlurmOptions,
) -> Result<Job> {
    validate(&options, plan.grid.len())?;
    let mut o = plan.overrides.clone();
    if let Some(r) = o.rig.as_mut() {
        r.path = cwd.join(&r.path);
    }
    Ok(Job {
        exe: cwd.join(exe),
        spec: cwd.join(spec),
        workdir: cwd.to_path_buf(),
        output: cwd.join(&plan.output),
        points: plan.grid.len(),
        options,
        flags: o.flags(),
    })
}

fn header(
    j: &Job,
    name: &str,
    array: Option<u64>,
    cpus: u32,
    log: (&Path, &str),
    lines: &mut Vec<String>,
) -> Result<()> {
    lines.push(format!("#SBATCH --job-name={name}"));
    if let Some(n) = array {
        lines.push(format!("#SBATCH --array=0-{}", n - 1));
    }
    lines.push("#SBATCH --ntasks=1".into());
    lines.push(format!("#SBATCH --cpus-per-task={cpus}"));
    if let Some(p) = &j.options.partition {
        lines.push(format!("#SBATCH --partition={p}"));
    }
    if let Some(t) = &j.options.time {
        lines.push(format!("#SBATCH --time={t}"));
    }
    lines.push(format!(
        "#SBATCH --output={}",
        directive_path(j, log.0, log.1)?
    ));
    Ok(())
}

/// Where the scripts, logs and outputs of a job go, and the job's name.
struct Places {
    /// The directory of the scripts and logs: that of the output.
    dir: PathBuf,
    /// The output's file stem.
    stem: String,
    /// The stem with only the characters a job name may carry.
    name: String,
    array_path: PathBuf,
    merge_path: PathBuf,
    dataset: PathBuf,
    merged: PathBuf,
}

impl Places {
    fn of(j: &Job) -> Places {
        let dir = j
            .output
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| j.workdir.clone());
        let stem = j
            .output
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "sweep".into());
        let name = stem
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "._-".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        Places {
            array_path: dir.join(format!("{stem}.slurm.sh")),
            merge_path: dir.join(format!("{stem}.merge.slurm.sh")),
            dataset: dataset_dir(&j.output),
            merged: j.output.clone(),
            dir,
            stem,
            name,
        }
    }
}

/// The array job's script: one task per shard, each resuming from its checkpoints.
fn array_script(j: &Job, p: &Places) -> Result<Vec<String>> {
    let n = j.options.shards;
    let version = env!("CARGO_PKG_VERSION");
    let submit = submit_command(&p.array_path, &p.merge_path);
    let mut a = vec![
        "#!/bin/bash".to_string(),
        format!(
            "# drillsweep {version}: {} as {n} shard(s) of its {} points, one array task per shard.",
            j.spec.display(),
            j.points
        ),
        format!("# Written by `drillsweep slurm`; the merge job is {}.", p.merge_path.display()),
        format!("# Submit both:  {submit}"),
        "# Rerun one failed shard K alone (it resumes from its checkpoints):".to_string(),
        format!("#   sbatch --array=K {}", sh_path(&p.array_path)),
    ];
    let log = p.dir.join(format!("{}.slurm-", p.stem));
    header(
        j,
        &format!("drillsweep-{}", p.name),
        Some(n),
        j.options.cpus,
        (&log, "%A_%a.log"),
        &mut a,
    )?;
    a.extend([
        "set -euo pipefail".to_string(),
        format!("cd {}", sh_path(&j.workdir)),
        format!(
            "exec {} run {}{} --shard \"$SLURM_ARRAY_TASK_ID/{n}\" --threads \"$SLURM_CPUS_PER_TASK\" --quiet --resume",
            sh_path(&j.exe),
            sh_path(&j.spec),
            j.flags
                .iter()
                .map(|f| format!(" {}", sh_quote(f)))
                .collect::<String>()
        ),
    ]);
    Ok(a)
}

/// The merge job's script.
fn merge_script(j: &Job, p: &Places) -> Result<Vec<String>> {
    let n = j.options.shards;
    let version = env!("CARGO_PKG_VERSION");
    let mut m = vec![
        "#!/bin/bash".to_string(),
        format!(
            "# drillsweep {version}: merges the {n} shard(s) in {} into {}.",
            p.dataset.display(),
            p.merged.display()
        ),
        format!(
            "# Written by `drillsweep slurm`; submit it after {} with --dependency=afterok:<array job id>.",
            p.array_path.display()
        ),
    ];
    let log = p.dir.join(format!("{}.merge-", p.stem));
    // The merge streams on one thread.
    header(
        j,
        &format!("drillsweep-{}-merge", p.name),
        None,
        1,
        (&log, "%j.log"),
        &mut m,
    )?;
    m.extend([
        "set -euo pipefail".to_string(),
        format!("cd {}", sh_path(&j.workdir)),
        format!(
            "exec {} merge {} -o {}",
            sh_path(&j.exe),
            sh_path(&p.dataset),
            sh_path(&p.merged)
        ),
    ]);
    Ok(m)
}

/// The text of both scripts.
pub fn scripts(j: &Job) -> Result<Scripts> {
    let p = Places::of(j);
    let text = |v: Vec<String>| v.join("\n") + "\n";
    let array = text(array_script(j, &p)?);
    let merge = text(merge_script(j, &p)?);
    Ok(Scripts {
        array_path: p.array_path,
        array,
        merge_path: p.merge_path,
        merge,
        dataset: p.dataset,
        merged: p.merged,
    })
}

/// The shell command that submits both scripts, the merge after the array.
pub fn submit_command(array: &Path, merge: &Path) -> String {
    format!(
        "jid=$(sbatch --parsable {}) && sbatch --parsable --dependency=afterok:${{jid%%;*}} {}",
        sh_path(array),
        sh_path(merge)
    )
}

/// Writes a script atomically, executable.
fn write_script(path: &Path, text: &str) -> Result<()> {
    use std::io::Write;
    let mut f = AtomicFile::create(path)?;
    f.write_all(text.as_bytes())
        .map_err(|e| Error::io(f.tmp(), e))?;
    #[cfg(unix)]
    f.set_mode(0o755)?;
    Ok(f.commit()?)
}

/// Writes both scripts.
pub fn write(s: &Scripts) -> Result<()> {
    write_script(&s.array_path, &s.array)?;
    write_script(&s.merge_path, &s.merge)
}

/// The job id in `sbatch --parsable` output: `ID` or `ID;CLUSTER`.
pub fn parse_job_id(out: &str) -> Option<String> {
    let id = out.trim().split(';').next()?.trim();
    (!id.is_empty() && id.bytes().all(|b| b.is_ascii_digit())).then(|| id.to_string())
}

fn sbatch(args: &[&str]) -> Result<String> {
    let o = std::process::Command::new("sbatch").args(args).output().map_err(|e| {
        CliError::Sweep(Error::io(
            "sbatch",
            std::io::Error::new(
                e.kind(),
                format!("cannot run it ({e}); is this a SLURM submit host? Without --submit only the scripts are written"),
            ),
        ))
    })?;
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    if !o.status.success() {
        let err = String::from_utf8_lossy(&o.stderr);
        return Err(CliError::Sweep(Error::io(
            "sbatch",
            std::io::Error::other(format!(
                "`sbatch {}` failed ({}): {}",
                args.join(" "),
                o.status,
                err.trim().replace('\n', "; ")
            )),
        )));
    }
    parse_job_id(&out).ok_or_else(|| {
        CliError::Sweep(Error::io(
            "sbatch",
            std::io::Error::other(format!(
                "`sbatch {}` printed no job id: {:?}",
                args.join(" "),
                out.trim()
            )),
        ))
    })
}

/// Submits the array job, then the merge job with `--dependency=afterok:<array id>`;
/// returns both job ids.
pub fn submit(s: &Scripts) -> Result<(String, String)> {
    let array = sbatch(&["--parsable", &s.array_path.to_string_lossy()])?;
    let dep = format!("--dependency=afterok:{array}");
    let merge = sbatch(&["--parsable", &dep, &s.merge_path.to_string_lossy()])?;
    Ok((array, merge))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test_job(options: SlurmOptions) -> Job {
        let plan = drillsweep_sweep::spec::Spec::parse(
            "name = \"t\"\n[axes]\nw0 = [2e4, 3e4, 4e4]\nomega0 = [4.0, 9.0]\n[stability]\n[output]\npath = \"results/t.parquet\"\n",
        )
        .unwrap()
        .study;
        job(
            &plan,
            Path::new("sweeps/t.toml"),
            Path::new("/opt/bin/drillsweep"),
            Path::new("/home/u/w"),
            options,
        )
        .unwrap()
    }

    fn opts(shards: u64) -> SlurmOptions {
        SlurmOptions {
            shards,
            partition: Some("debug".into()),
            time: Some("01:30:00".into()),
            cpus: 4,
        }
    }

    #[test]
    fn the_array_script_runs_one_shard_per_task() {
        let s = scripts(&test_job(opts(3))).unwrap();
        assert_eq!(s.array_path, PathBuf::from("/home/u/w/results/t.slurm.sh"));
        assert_eq!(
            s.merge_path,
            PathBuf::from("/home/u/w/results/t.merge.slurm.sh")
        );
        assert_eq!(s.dataset, PathBuf::from("/home/u/w/results/t"));
        let lines: Vec<&str> = s.array.lines().collect();
        assert_eq!(lines[0], "#!/bin/bash");
        for want in [
            "#SBATCH --array=0-2",
            "#SBATCH --job-name=drillsweep-t",
            "#SBATCH --ntasks=1",
            "#SBATCH --cpus-per-task=4",
            "#SBATCH --partition=debug",
            "#SBATCH --time=01:30:00",
            "#SBATCH --output=/home/u/w/results/t.slurm-%A_%a.log",
            "set -euo pipefail",
            "cd /home/u/w",
            "exec /opt/bin/drillsweep run /home/u/w/sweeps/t.toml --shard \"$SLURM_ARRAY_TASK_ID/3\" \
             --threads \"$SLURM_CPUS_PER_TASK\" --quiet --resume",
        ] {
            assert!(lines.contains(&want), "missing {want:?} in\n{}", s.array);
        }
        // sbatch stops reading directives at the first command.
        let last_directive = lines
            .iter()
            .rposition(|l| l.starts_with("#SBATCH"))
            .unwrap();
        let first_command = lines.iter().position(|l| !l.starts_with('#')).unwrap();
        assert!(last_directive < first_command, "{}", s.array);
        assert_eq!(
            s.array.matches("--array=").count(),
            2,
            "the directive and the rerun hint"
        );
    }

    #[test]
    fn the_merge_script_merges_the_directory_into_the_whole_run_path() {
        let s = scripts(&test_job(opts(2))).unwrap();
        let lines: Vec<&str> = s.merge.lines().collect();
        for want in [
            "#SBATCH --job-name=drillsweep-t-merge",
            "#SBATCH --cpus-per-task=1",
            "#SBATCH --partition=debug",
            "#SBATCH --time=01:30:00",
            "#SBATCH --output=/home/u/w/results/t.merge-%j.log",
            "exec /opt/bin/drillsweep merge /home/u/w/results/t -o /home/u/w/results/t.parquet",
        ] {
            assert!(lines.contains(&want), "missing {want:?} in\n{}", s.merge);
        }
        assert!(!s.merge.contains("--array"));
        assert!(s.array.contains(
            "# Submit both:  jid=$(sbatch --parsable /home/u/w/results/t.slurm.sh) && sbatch --parsable \
             --dependency=afterok:${jid%%;*} /home/u/w/results/t.merge.slurm.sh"
        ));
    }

    #[test]
    fn optional_directives_are_left_out_and_paths_are_quoted() {
        let plan = drillsweep_sweep::spec::Spec::parse(
            "name = \"t\"\n[stability]\n[output]\npath = \"r/t.parquet\"\n",
        )
        .unwrap()
        .study;
        let o = SlurmOptions {
            shards: 1,
            partition: None,
            time: None,
            cpus: 1,
        };
        let j = job(
            &plan,
            Path::new("my spec's.toml"),
            Path::new("/bin/drillsweep"),
            Path::new("/w"),
            o,
        )
        .unwrap();
        let s = scripts(&j).unwrap();
        assert!(s.array.contains("#SBATCH --array=0-0\n"));
        assert!(!s.array.contains("--partition") && !s.array.contains("--time"));
        assert!(
            s.array.contains(r"run '/w/my spec'\''s.toml' --shard"),
            "{}",
            s.array
        );
        // A log path an #SBATCH line cannot carry is refused, naming it.
        let j = job(
            &plan,
            Path::new("t.toml"),
            Path::new("/bin/drillsweep"),
            Path::new("/my work"),
            j.options,
        )
        .unwrap();
        let e = scripts(&j).unwrap_err().to_string();
        assert!(
            e.contains("/my work/r/t.slurm-") && e.contains("whitespace"),
            "{e}"
        );
    }

    #[test]
    fn options_are_validated_with_the_flag_and_the_rule() {
        let cases = [
            (
                SlurmOptions {
                    shards: 0,
                    ..opts(1)
                },
                "--shards \"0\": must be >= 1",
            ),
            (
                SlurmOptions {
                    shards: 7,
                    ..opts(1)
                },
                "--shards \"7\": must not exceed the grid's 6 points",
            ),
            (
                SlurmOptions { cpus: 0, ..opts(1) },
                "--cpus \"0\": must be >= 1",
            ),
            (
                SlurmOptions {
                    time: Some("1:30".into()),
                    ..opts(1)
                },
                "--time \"1:30\": expected HH:MM:SS",
            ),
            (
                SlurmOptions {
                    time: Some("01:60:00".into()),
                    ..opts(1)
                },
                "below 60",
            ),
            (
                SlurmOptions {
                    time: Some("00:00:00".into()),
                    ..opts(1)
                },
                "longer than 00:00:00",
            ),
            (
                SlurmOptions {
                    time: Some("1-00:00:00".into()),
                    ..opts(1)
                },
                "expected HH:MM:SS",
            ),
            (
                SlurmOptions {
                    partition: Some("a b".into()),
                    ..opts(1)
                },
                "--partition \"a b\"",
            ),
        ];
        for (o, needle) in cases {
            let e = validate(&o, 6).unwrap_err();
            assert_eq!(e.exit_code(), 2);
            assert!(e.to_string().contains(needle), "{e} / {needle}");
        }
        for t in ["00:10:00", "100:00:00", "0:00:01"] {
            validate_time(t).unwrap();
        }
        validate(&opts(6), 6).unwrap();
    }

    #[test]
    fn job_ids_are_read_from_parsable_output() {
        assert_eq!(parse_job_id("1234\n").as_deref(), Some("1234"));
        assert_eq!(parse_job_id("1234;cluster\n").as_deref(), Some("1234"));
        assert_eq!(parse_job_id("Submitted batch job 12"), None);
        assert_eq!(parse_job_id(""), None);
    }

    #[test]
    fn scripts_are_written_atomically_and_executable() {
        let d = std::env::temp_dir().join(format!("drillsweep-slurm-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        let mut s = scripts(&test_job(opts(2))).unwrap();
        s.array_path = d.join("a/t.slurm.sh");
        s.merge_path = d.join("a/t.merge.slurm.sh");
        write(&s).unwrap();
        assert_eq!(std::fs::read_to_string(&s.array_path).unwrap(), s.array);
        assert_eq!(std::fs::read_to_string(&s.merge_path).unwrap(), s.merge);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&s.array_path)
                .unwrap()
                .permissions()
                .mode();
            assert_eq!(mode & 0o111, 0o111);
        }
        let left: Vec<_> = std::fs::read_dir(d.join("a"))
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left.len(), 2, "{left:?}");
        std::fs::remove_dir_all(&d).unwrap();
    }
}
