//! `actinet sweep --slurm`: the `sbatch` job-array script whose task i runs manifest row i
//! (`actinet sweep-task DIR --index $SLURM_ARRAY_TASK_ID`). Tasks write only their own run
//! folder; `actinet sweep … --collect` rebuilds the manifest from the folders afterwards.

use super::SweepError;
use crate::error::SceneError;
use std::path::Path;

/// Job settings of the array (flags of `actinet sweep --slurm`).
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmSettings {
    /// Wall-time limit of one task, in a SLURM time format (`HH:MM:SS`, `D-HH:MM:SS`, minutes).
    pub time: String,
    /// Memory of one task (`2G`, `500M`).
    pub mem: String,
    /// Partition, or the cluster's default.
    pub partition: Option<String>,
    /// Most tasks running at once (`--array=0-(n-1)%K`), or no limit.
    pub max_running: Option<u32>,
    /// CPUs per task (the runs' `run.threads`).
    pub cpus_per_task: u32,
    /// Extra `#SBATCH` options, verbatim (`--account=abc`, `--qos=short`).
    pub extra: Vec<String>,
}

impl SlurmSettings {
    /// Checks the flags, naming the one that is wrong.
    pub fn check(&self) -> Result<(), SweepError> {
        let fail = |key: &str, value: &str, allowed: &str| {
            SweepError::File(SceneError::Invalid {
                file: "actinet sweep".into(),
                key: key.into(),
                value: value.into(),
                allowed: allowed.into(),
            })
        };
        let t = &self.time;
        if t.is_empty()
            || !t
                .chars()
                .all(|c| c.is_ascii_digit() || c == ':' || c == '-')
        {
            return Err(fail(
                "--slurm-time",
                t,
                "must be a SLURM time: minutes, HH:MM:SS or D-HH:MM:SS",
            ));
        }
        let m = &self.mem;
        let digits = m.trim_end_matches(['K', 'M', 'G', 'T']);
        if digits.is_empty()
            || !digits.chars().all(|c| c.is_ascii_digit())
            || m.len() > digits.len() + 1
        {
            return Err(fail(
                "--slurm-mem",
                m,
                "must be a SLURM memory size: an integer with an optional unit K, M, G or T",
            ));
        }
        if self.max_running == Some(0) {
            return Err(fail("--slurm-max-running", "0", "must be at least 1"));
        }
        for x in &self.extra {
            if !x.starts_with('-') || x.contains('\n') {
                return Err(fail(
                    "--slurm-option",
                    x,
                    "must be one sbatch option on one line, e.g. --account=abc",
                ));
            }
        }
        Ok(())
    }
}

/// The job-array script for a sweep of `tasks` runs in the folder `out` (absolute), run by
/// the binary `actinet` (absolute; it must be reachable from the compute nodes).
pub fn script(out: &Path, actinet: &Path, tasks: usize, s: &SlurmSettings) -> String {
    let out = out.display();
    let mut array = format!("0-{}", tasks.saturating_sub(1));
    if let Some(k) = s.max_running {
        array.push_str(&format!("%{k}"));
    }
    let mut lines =
        vec![
        "#!/bin/bash".to_string(),
        format!("# actinet {}: one array task per row of manifest.csv.", crate::VERSION),
        "# Submit: sbatch sweep.sbatch; afterwards: actinet sweep SWEEP.toml --out DIR --collect"
            .into(),
        "#SBATCH --job-name=actinet-sweep".into(),
        format!("#SBATCH --array={array}"),
        format!("#SBATCH --chdir={out}"),
        format!("#SBATCH --output={out}/slurm/%A_%a.out"),
        format!("#SBATCH --error={out}/slurm/%A_%a.err"),
        format!("#SBATCH --time={}", s.time),
        format!("#SBATCH --mem={}", s.mem),
        "#SBATCH --ntasks=1".into(),
        format!("#SBATCH --cpus-per-task={}", s.cpus_per_task),
    ];
    if let Some(p) = &s.partition {
        lines.push(format!("#SBATCH --partition={p}"));
    }
    lines.extend(s.extra.iter().map(|x| format!("#SBATCH {x}")));
    lines.push(format!(
        "exec {} sweep-task {} --index \"$SLURM_ARRAY_TASK_ID\"",
        shell_quote(&actinet.display().to_string()),
        shell_quote(&out.to_string())
    ));
    lines.join("\n") + "\n"
}

fn shell_quote(s: &str) -> String {
    if s.chars()
        .all(|c| c.is_ascii_alphanumeric() || "/._-+=:".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> SlurmSettings {
        SlurmSettings {
            time: "01:00:00".into(),
            mem: "2G".into(),
            partition: Some("short".into()),
            max_running: Some(8),
            cpus_per_task: 1,
            extra: vec!["--account=lab".into()],
        }
    }

    #[test]
    fn script_has_the_array_and_the_task_command() {
        let s = script(
            Path::new("/data/sw eep"),
            Path::new("/bin/actinet"),
            12,
            &settings(),
        );
        assert!(s.starts_with("#!/bin/bash\n"));
        for want in [
            "#SBATCH --array=0-11%8\n",
            "#SBATCH --time=01:00:00\n",
            "#SBATCH --mem=2G\n",
            "#SBATCH --partition=short\n",
            "#SBATCH --account=lab\n",
            "#SBATCH --output=/data/sw eep/slurm/%A_%a.out\n",
            "exec /bin/actinet sweep-task '/data/sw eep' --index \"$SLURM_ARRAY_TASK_ID\"\n",
        ] {
            assert!(s.contains(want), "{want:?} missing in\n{s}");
        }
    }

    #[test]
    fn bad_flags_are_named() {
        for (f, want) in [
            (
                SlurmSettings {
                    time: "1h".into(),
                    ..settings()
                },
                "--slurm-time = 1h",
            ),
            (
                SlurmSettings {
                    mem: "lots".into(),
                    ..settings()
                },
                "--slurm-mem = lots",
            ),
            (
                SlurmSettings {
                    mem: "2GG".into(),
                    ..settings()
                },
                "--slurm-mem = 2GG",
            ),
            (
                SlurmSettings {
                    max_running: Some(0),
                    ..settings()
                },
                "--slurm-max-running",
            ),
            (
                SlurmSettings {
                    extra: vec!["account".into()],
                    ..settings()
                },
                "--slurm-option",
            ),
        ] {
            let e = f.check().unwrap_err().to_string();
            assert!(e.contains(want), "{want:?} not in {e:?}");
        }
        settings().check().unwrap();
    }
}
