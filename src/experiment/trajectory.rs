//! `trajectory-<k>.csv`: every agent step of every episode of a trial, seed episodes included,
//! exactly enough to rebuild the replay buffer before any episode bit for bit and to re-run an
//! episode through the environment (`mcts-cem replay --trajectory`).
//!
//! One row per agent step: `episode, phase, step`, the observation `obs_*`, the planner's action
//! `action_*` as the planner returned it (what the buffer stores; the environment clips it, and out
//! of bounds it is only where the planner does not clip, as Tschantz's CEM and MCTS-CEM at
//! `action_clip = "none"`; HalfCheetah's control cost is charged on it as it is), the reward summed
//! over the action repeat, the raw steps it covered, and the environment's physical state `state_*`
//! at that observation (`Env::state`: Pendulum θ, θ̇; Mountain Car x, v; HalfCheetah qpos then
//! qvel, the pitch qpos[2] unwrapped). Each episode ends with a row of its final observation and
//! state, its action, reward and raw steps empty. Floats print as the shortest decimal that reads
//! back to the same f64.

use serde::{Deserialize, Serialize};
use std::fmt::Write;

use super::error::TrajectoryError;
use super::records::Phase;
use crate::model::{ReplayBuffer, Transition};

/// One agent step: what was seen, done and got.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryStep {
    pub obs: Vec<f64>,
    /// The environment's physical state at `obs`.
    pub state: Vec<f64>,
    /// The planner's action as returned (not clipped by the environment); `None` on an
    /// episode's final row.
    pub action: Option<Vec<f64>>,
    /// Reward summed over the action repeat.
    pub reward: Option<f64>,
    /// Raw environment steps the action covered.
    pub raw_steps: Option<usize>,
}

/// One episode's steps, its final observation last.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeTrajectory {
    pub episode: usize,
    pub phase: Phase,
    pub steps: Vec<TrajectoryStep>,
}

impl EpisodeTrajectory {
    /// The episode's agent-level transitions, as the replay buffer holds them.
    pub fn transitions(&self) -> impl Iterator<Item = Transition> + '_ {
        self.steps.windows(2).map(|w| Transition {
            state: w[0].obs.clone(),
            action: w[0].action.clone().expect("only the final row has no action"),
            reward: w[0].reward.expect("only the final row has no reward"),
            next_state: w[1].obs.clone(),
        })
    }
}

/// The replay buffer as it stood before episode `before` (every earlier episode's transitions).
pub fn rebuild_buffer(episodes: &[EpisodeTrajectory], before: usize) -> ReplayBuffer {
    let mut buffer = ReplayBuffer::default();
    for e in episodes.iter().filter(|e| e.episode < before) {
        for t in e.transitions() {
            buffer.push(t);
        }
    }
    buffer
}

fn header(obs: usize, action: usize, state: usize) -> String {
    let mut h = String::from("episode,phase,step");
    let names = |h: &mut String, prefix: &str, n: usize| (0..n).for_each(|i| write!(h, ",{prefix}_{i}").unwrap());
    names(&mut h, "obs", obs);
    names(&mut h, "action", action);
    h.push_str(",reward,raw_steps");
    names(&mut h, "state", state);
    h
}

/// The file's text.
pub fn trajectory_csv(episodes: &[EpisodeTrajectory]) -> String {
    let first = episodes.first().and_then(|e| e.steps.first());
    let (obs, state) = first.map_or((0, 0), |s| (s.obs.len(), s.state.len()));
    let action_dim = first.and_then(|s| s.action.as_ref()).map_or(0, Vec::len);
    let mut out = header(obs, action_dim, state) + "\n";
    for e in episodes {
        for (i, s) in e.steps.iter().enumerate() {
            write!(out, "{},{},{i}", e.episode, e.phase.as_str()).unwrap();
            s.obs.iter().for_each(|x| write!(out, ",{x}").unwrap());
            match &s.action {
                Some(a) => a.iter().for_each(|x| write!(out, ",{x}").unwrap()),
                None => (0..action_dim).for_each(|_| out.push(',')),
            }
            let (reward, raw) = (s.reward.map(|r| r.to_string()).unwrap_or_default(), s.raw_steps.map(|r| r.to_string()).unwrap_or_default());
            write!(out, ",{reward},{raw}").unwrap();
            s.state.iter().for_each(|x| write!(out, ",{x}").unwrap());
            out.push('\n');
        }
    }
    out
}

/// Read a trajectory file back; the error names the line.
pub fn parse_trajectory(text: &str) -> Result<Vec<EpisodeTrajectory>, TrajectoryError> {
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().ok_or(TrajectoryError::Empty)?.split(',').collect();
    let count = |prefix: &str| head.iter().filter(|h| h.starts_with(prefix)).count();
    let (obs, action, state) = (count("obs_"), count("action_"), count("state_"));
    if head.len() != 5 + obs + action + state || head[..3] != ["episode", "phase", "step"] {
        return Err(TrajectoryError::Header);
    }
    let mut out: Vec<EpisodeTrajectory> = Vec::new();
    for (i, line) in lines.enumerate() {
        let at = |why: String| TrajectoryError::Line { line: i + 2, why };
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != head.len() {
            return Err(at(format!("{} cells, the header has {}", cells.len(), head.len())));
        }
        let float = |c: &str| c.parse::<f64>().map_err(|_| at(format!("`{c}` is not a number")));
        let floats = |cs: &[&str]| cs.iter().map(|c| float(c)).collect::<Result<Vec<f64>, TrajectoryError>>();
        let episode: usize = cells[0].parse().map_err(|_| at(format!("episode `{}`", cells[0])))?;
        let phase = match cells[1] {
            "seed" => Phase::Seed,
            "plan" => Phase::Plan,
            other => return Err(at(format!("phase `{other}`"))),
        };
        let (o, a) = (3 + obs, 3 + obs + action);
        let final_row = cells[o..a].iter().all(|c| c.is_empty());
        let step = TrajectoryStep {
            obs: floats(&cells[3..o])?,
            action: if final_row { None } else { Some(floats(&cells[o..a])?) },
            reward: if final_row { None } else { Some(float(cells[a])?) },
            raw_steps: if final_row { None } else { Some(cells[a + 1].parse().map_err(|_| at(format!("raw_steps `{}`", cells[a + 1])))?) },
            state: floats(&cells[a + 2..])?,
        };
        // Only an episode's last row has no action (its final observation): a row without one
        // inside an episode, or an episode ending on a row with one, is a damaged file.
        let after_final = out.last().filter(|e| e.episode == episode).and_then(|e| e.steps.last()).is_some_and(|s| s.action.is_none());
        if after_final {
            return Err(at(format!("episode {episode} goes on after a row without an action (only its final row has none)")));
        }
        if let Some(unfinished) = out.last().filter(|e| e.episode != episode && e.steps.last().is_some_and(|s| s.action.is_some())) {
            return Err(at(format!("episode {} ended on the line before without its final row (one with no action)", unfinished.episode)));
        }
        match out.last_mut() {
            Some(e) if e.episode == episode => e.steps.push(step),
            _ => out.push(EpisodeTrajectory { episode, phase, steps: vec![step] }),
        }
    }
    if let Some(unfinished) = out.last().filter(|e| e.steps.last().is_some_and(|s| s.action.is_some())) {
        let lines = text.lines().count();
        return Err(TrajectoryError::Line {
            line: lines,
            why: format!("episode {} ends the file without its final row (one with no action)", unfinished.episode),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_trajectory_round_trips_every_float_exactly() {
        let step = |x: f64, last: bool| TrajectoryStep {
            obs: vec![x, -1.0 / 3.0],
            state: vec![std::f64::consts::PI * x, 1e-300],
            action: (!last).then(|| vec![2.5 * x + 0.1]),
            reward: (!last).then_some(-x / 7.0),
            raw_steps: (!last).then_some(3),
        };
        let episodes = vec![
            EpisodeTrajectory { episode: 0, phase: Phase::Seed, steps: vec![step(0.1, false), step(0.2, false), step(0.3, true)] },
            EpisodeTrajectory { episode: 1, phase: Phase::Plan, steps: vec![step(1.1, false), step(1.2, true)] },
        ];
        let text = trajectory_csv(&episodes);
        assert!(text.starts_with("episode,phase,step,obs_0,obs_1,action_0,reward,raw_steps,state_0,state_1\n"));
        assert_eq!(parse_trajectory(&text).unwrap(), episodes);
        assert_eq!(parse_trajectory(""), Err(TrajectoryError::Empty));
        assert_eq!(parse_trajectory("a,b\n"), Err(TrajectoryError::Header));
        let torn = text.replacen("0.1,", "x,", 1);
        assert_eq!(parse_trajectory(&torn).unwrap_err().to_string(), "line 2: `x` is not a number");
        // A row inside an episode that lost its action, reward and raw-step cells (it read as the
        // episode's final row, and rebuilding the buffer panicked on it).
        let mut rows: Vec<String> = text.lines().map(String::from).collect();
        let cells: Vec<&str> = rows[1].split(',').collect();
        rows[1] = [&cells[..5], &["", "", ""], &cells[8..]].concat().join(",");
        let err = parse_trajectory(&(rows.join("\n") + "\n")).unwrap_err().to_string();
        assert_eq!(err, "line 3: episode 0 goes on after a row without an action (only its final row has none)");
        // An episode whose final row was dropped, inside the file and at its end.
        let dropped: Vec<&str> = text.lines().enumerate().filter(|(i, _)| *i != 3).map(|(_, l)| l).collect();
        assert!(parse_trajectory(&(dropped.join("\n") + "\n")).unwrap_err().to_string().contains("episode 0 ended on the line before without its final row"));
        let cut: Vec<&str> = text.lines().take(5).collect();
        assert_eq!(
            parse_trajectory(&(cut.join("\n") + "\n")).unwrap_err().to_string(),
            "line 5: episode 1 ends the file without its final row (one with no action)"
        );
        let buffer = rebuild_buffer(&episodes, 1);
        assert_eq!(buffer.len(), 2, "episode 0's two transitions");
        assert_eq!(buffer.transitions()[1].next_state, vec![0.3, -1.0 / 3.0]);
    }
}
