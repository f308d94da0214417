//! `VecSim`: the batch of worlds, with numpy in and out. Every call that steps physics goes
//! through [`detached`]: without the GIL, and interruptible by Ctrl-C (the batch is closed
//! then, since a half-done call leaves it inconsistent).

use crate::config::build_config;
use crate::error::{ActionError, ClosedError, ConfigError, detached, py_err};
use crate::mapping::PyActionMapping;
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pead_controller::ActionMapping;
use pead_sim::{EnvSnapshot, Observation, SimError, StepResult, VecSim, Work};
use pyo3::exceptions::PyRuntimeWarning;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList};
use std::ffi::CString;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// The keys of `step`'s info dict, in order.
pub const INFO_KEYS: [&str; 8] = [
    "depth_mm",
    "success",
    "overload",
    "peak_force_n",
    "peak_moment_nm",
    "max_penetration_um",
    "steps",
    "autoreset",
];

/// The keys of `step`'s info dict, in order (the envs' infos hold exactly these).
#[pyfunction]
pub fn info_keys() -> Vec<&'static str> {
    INFO_KEYS.to_vec()
}

/// A seed as u64, or a `ConfigError` naming it (bools, negatives, ≥ 2**64 and non-integers).
fn seed_from(i: usize, s: &Bound<'_, PyAny>) -> PyResult<u64> {
    let ok = !s.is_instance_of::<PyBool>();
    ok.then(|| s.extract::<u64>().ok())
        .flatten()
        .ok_or_else(|| {
            ConfigError::new_err(format!(
                "invalid config: seed[{i}] = {s}: seeds must be integers in [0, 2**64)"
            ))
        })
}

/// Copies a 2-D float32 or float64 array with `dim` columns into one row-major buffer (one
/// allocation per call: this is every step's path).
pub fn float_rows(a: &Bound<'_, PyAny>, dim: usize) -> PyResult<Vec<f64>> {
    let (shape, flat): (Vec<usize>, Vec<f64>) =
        if let Ok(x) = a.extract::<PyReadonlyArray2<'_, f64>>() {
            (x.shape().to_vec(), x.as_array().iter().copied().collect())
        } else if let Ok(x) = a.extract::<PyReadonlyArray2<'_, f32>>() {
            (
                x.shape().to_vec(),
                x.as_array().iter().map(|&v| f64::from(v)).collect(),
            )
        } else {
            return Err(ActionError::new_err(format!(
                "actions must be a 2-D float32 or float64 numpy array with {dim} columns"
            )));
        };
    if shape[1] != dim {
        return Err(ActionError::new_err(format!(
            "actions must have {dim} columns, got shape {shape:?}"
        )));
    }
    Ok(flat)
}

/// (n, l) actions as n rows of the six gains' factors, through `mapping` when one is set.
fn actions_from(
    a: &Bound<'_, PyAny>,
    n: usize,
    mapping: Option<&ActionMapping>,
) -> PyResult<Vec<[f64; 6]>> {
    let dim = mapping.map_or(6, ActionMapping::reduced_dim);
    let flat = float_rows(a, dim)?;
    let rows = flat.len() / dim;
    if rows != n {
        return Err(ActionError::new_err(format!(
            "actions must have shape ({n}, {dim}), got ({rows}, {dim})"
        )));
    }
    flat.chunks_exact(dim)
        .map(|r| match mapping {
            Some(m) => {
                let full = m.extend(r).map_err(py_err)?;
                Ok(std::array::from_fn(|i| full[i]))
            }
            None => Ok(std::array::from_fn(|i| r[i])),
        })
        .collect()
}

/// Batched step results as fresh numpy arrays: obs, reward, terminated, truncated, info.
type StepArrays<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyDict>,
);

fn step_arrays<'py>(py: Python<'py>, rs: &[StepResult]) -> PyResult<StepArrays<'py>> {
    let n = rs.len();
    let obs = Array2::from_shape_fn((n, 12), |(i, j)| rs[i].obs[j]);
    let col = |f: &dyn Fn(&StepResult) -> f64| Array1::from_iter(rs.iter().map(f)).into_pyarray(py);
    let flag =
        |f: &dyn Fn(&StepResult) -> bool| Array1::from_iter(rs.iter().map(f)).into_pyarray(py);
    let columns = [
        col(&|r| r.info.depth_mm).into_any(),
        flag(&|r| r.info.success).into_any(),
        flag(&|r| r.info.overload).into_any(),
        col(&|r| r.info.peak_force_n).into_any(),
        col(&|r| r.info.peak_moment_nm).into_any(),
        col(&|r| r.info.max_penetration_um).into_any(),
        Array1::from_iter(rs.iter().map(|r| r.info.steps as i64))
            .into_pyarray(py)
            .into_any(),
        flag(&|r| r.info.autoreset).into_any(),
    ];
    let info = PyDict::new(py);
    for (key, column) in INFO_KEYS.iter().zip(columns) {
        info.set_item(key, column)?;
    }
    Ok((
        obs.into_pyarray(py),
        col(&|r| r.reward),
        flag(&|r| r.terminated),
        flag(&|r| r.truncated),
        info,
    ))
}

fn obs_array<'py>(py: Python<'py>, obs: &[Observation]) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((obs.len(), 12), |(i, j)| obs[i][j]).into_pyarray(py)
}

fn warn(py: Python<'_>, msg: String) -> PyResult<()> {
    let msg = CString::new(msg).expect("no NUL in the message");
    PyErr::warn(py, &py.get_type::<PyRuntimeWarning>(), &msg, 1)
}

/// N independent simulated assembly environments stepped on a thread pool.
#[pyclass(module = "pead._native", name = "VecSim")]
pub struct PyVecSim {
    inner: Option<VecSim>,
    mapping: Option<ActionMapping>,
    /// Solver passes per call of one env: whether a call is long enough to watch for Ctrl-C.
    work: Work,
}

impl PyVecSim {
    fn sim(&mut self) -> PyResult<&mut VecSim> {
        self.inner
            .as_mut()
            .ok_or_else(|| ClosedError::new_err("the environment is closed"))
    }

    /// Runs `work`, expected to cost `passes` solver passes, on the batch through
    /// [`detached`]; an interrupted call closes the batch.
    fn run<T: Send>(
        &mut self,
        py: Python<'_>,
        passes: f64,
        work: impl FnOnce(&mut VecSim) -> Result<T, SimError> + Send,
    ) -> PyResult<T> {
        let sim = self
            .inner
            .as_mut()
            .ok_or_else(|| ClosedError::new_err("the environment is closed"))?;
        let flag = Arc::clone(sim.interrupt_flag());
        let out = detached(py, &flag, passes, || work(sim));
        if flag.load(std::sync::atomic::Ordering::Relaxed) {
            self.inner = None;
        }
        out
    }
}

#[pymethods]
impl PyVecSim {
    /// Builds `num_envs` worlds of `preset` with `overrides` on `threads` worker threads.
    #[new]
    #[pyo3(signature = (num_envs, threads = 1, preset = "paper", overrides = None))]
    fn new(
        py: Python<'_>,
        num_envs: usize,
        threads: usize,
        preset: &str,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let config = build_config(preset, overrides)?;
        let cap = pead_sim::vec::max_threads();
        if threads > cap {
            warn(
                py,
                format!("threads={threads} capped at the machine's {cap} cores"),
            )?;
        }
        let work = config.work();
        if work.is_slow() {
            warn(
                py,
                format!(
                    "this config costs {:.0} solver passes per control step and env, {:.0}x the paper preset's: expect slow steps (physics.dt_s, control_period_s, solver_iterations, pgs_iterations)",
                    work.control_step,
                    work.control_step / pead_sim::SimConfig::paper().work().control_step
                ),
            )?;
        }
        let flag = Arc::new(AtomicBool::new(false));
        let sim = detached(py, &flag, num_envs as f64 * work.build, || {
            VecSim::with_interrupt(config, num_envs, threads, Arc::clone(&flag))
        })?;
        Ok(Self {
            inner: Some(sim),
            mapping: None,
            work,
        })
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> PyResult<usize> {
        self.inner
            .as_ref()
            .map(VecSim::len)
            .ok_or_else(|| ClosedError::new_err("closed"))
    }

    /// Resets env i with `seeds[i]` (integers in [0, 2**64)); returns the (n, 12) first
    /// observations.
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Vec<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let seeds = seeds
            .iter()
            .enumerate()
            .map(|(i, s)| seed_from(i, s))
            .collect::<PyResult<Vec<u64>>>()?;
        let passes = seeds.len() as f64 * self.work.reset;
        let obs = self.run(py, passes, |sim| sim.reset(&seeds))?;
        Ok(obs_array(py, &obs))
    }

    /// Resets env i with the commanded-pose error `errors[i]` = [x, y, z mm, rx, ry, rz rad].
    fn reset_with_errors<'py>(
        &mut self,
        py: Python<'py>,
        errors: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let errs = actions_from(errors, self.sim()?.len(), None)?;
        let passes = errs.len() as f64 * self.work.reset;
        let obs = self.run(py, passes, |sim| sim.reset_with_errors(&errs))?;
        Ok(obs_array(py, &obs))
    }

    /// Makes `step` take (n, l) reduced actions through `mapping` (None: the six gains' own).
    #[pyo3(signature = (mapping = None))]
    fn set_action_mapping(&mut self, mapping: Option<PyRef<'_, PyActionMapping>>) -> PyResult<()> {
        self.sim()?;
        self.mapping = mapping.map(|m| m.inner.clone());
        Ok(())
    }

    /// Steps every env with its row of the (n, l) `actions` (l = 6 without a mapping). With
    /// `autoreset` (gymnasium's NEXT_STEP mode) an env whose episode ended on the previous
    /// call is reset instead.
    #[pyo3(signature = (actions, autoreset = true))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        autoreset: bool,
    ) -> PyResult<StepArrays<'py>> {
        let n = self.sim()?.len();
        let acts = actions_from(actions, n, self.mapping.as_ref())?;
        // An autoreset step may reset instead: the dearer of the two bounds it.
        let passes = n as f64 * self.work.control_step.max(self.work.reset);
        let rs = self.run(py, passes, |sim| {
            if autoreset {
                sim.step_autoreset(&acts)
            } else {
                sim.step(&acts)
            }
        })?;
        step_arrays(py, &rs)
    }

    /// Actual peg-group poses (n, 6): x, y, z mm and rotation vector rad, in the hole frame.
    fn peg_poses<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let poses = self.sim()?.peg_poses();
        Ok(Array2::from_shape_fn((poses.len(), 6), |(i, j)| poses[i][j]).into_pyarray(py))
    }

    /// Env i's peg/block contact points after the last physics step, as arrays: `point_mm`
    /// (k, 3) and `normal` (k, 3) in the world frame (block top z = 0), `dist_mm` (k,),
    /// `impulse_n_s` (k,); impulse / dt_s is the force along the normal, on the pegs.
    fn contacts<'py>(&mut self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyDict>> {
        let sim = self.sim()?;
        let n = sim.len();
        let cs = sim.contacts(i).map_err(|_| {
            ActionError::new_err(format!("env index {i} out of range for {n} envs"))
        })?;
        let k = cs.len();
        let d = PyDict::new(py);
        d.set_item(
            "point_mm",
            Array2::from_shape_fn((k, 3), |(r, j)| cs[r].point_mm[j]).into_pyarray(py),
        )?;
        d.set_item(
            "normal",
            Array2::from_shape_fn((k, 3), |(r, j)| cs[r].normal[j]).into_pyarray(py),
        )?;
        d.set_item(
            "dist_mm",
            Array1::from_iter(cs.iter().map(|c| c.dist_mm)).into_pyarray(py),
        )?;
        d.set_item(
            "impulse_n_s",
            Array1::from_iter(cs.iter().map(|c| c.impulse_n_s)).into_pyarray(py),
        )?;
        Ok(d)
    }

    /// Per env a dict {seed, episodes, pending, actions (k, 6)}: what `restore` needs to rebuild
    /// the batch bit-identically (plain values and arrays, safe in a weights-only checkpoint).
    fn snapshot<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let snaps = self.sim()?.snapshot().map_err(py_err)?;
        let list = PyList::empty(py);
        for s in snaps {
            let d = PyDict::new(py);
            d.set_item("seed", s.seed)?;
            d.set_item("episodes", s.episodes)?;
            d.set_item("pending", s.pending)?;
            let k = s.actions.len();
            d.set_item(
                "actions",
                Array2::from_shape_fn((k, 6), |(i, j)| s.actions[i][j]).into_pyarray(py),
            )?;
            list.append(d)?;
        }
        Ok(list)
    }

    /// Rebuilds every env from `snapshot()` output by replaying its current episode; returns
    /// the (n, 12) current observations. A malformed snapshot is an `ActionError` naming the
    /// entry and field.
    fn restore<'py>(
        &mut self,
        py: Python<'py>,
        snapshots: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let list = snapshots
            .cast::<PyList>()
            .map_err(|_| ActionError::new_err("snapshots must be a list of dicts"))?;
        let mut snaps = Vec::with_capacity(list.len());
        for (i, item) in list.iter().enumerate() {
            let d = item
                .cast_into::<PyDict>()
                .map_err(|_| ActionError::new_err(format!("snapshots[{i}] must be a dict")))?;
            let field = |name: &str| {
                d.get_item(name)?
                    .ok_or_else(|| ActionError::new_err(format!("snapshots[{i}] lacks `{name}`")))
            };
            let bad = |name: &str, want: &str| {
                ActionError::new_err(format!("snapshots[{i}][`{name}`] must be {want}"))
            };
            let int = |name: &str| -> PyResult<u64> {
                let v = field(name)?;
                if v.is_instance_of::<PyBool>() {
                    return Err(bad(name, "an integer in [0, 2**64)"));
                }
                v.extract()
                    .map_err(|_| bad(name, "an integer in [0, 2**64)"))
            };
            let pending = field("pending")?
                .extract::<bool>()
                .map_err(|_| bad("pending", "a bool"))?;
            let actions = field("actions")?;
            let k = actions
                .getattr("shape")
                .and_then(|s| s.get_item(0))
                .and_then(|v| v.extract())
                .map_err(|_| bad("actions", "a (k, 6) float array"))?;
            snaps.push(EnvSnapshot {
                seed: int("seed")?,
                episodes: int("episodes")?,
                pending,
                actions: actions_from(&actions, k, None)?,
            });
        }
        let steps: usize = snaps.iter().map(|s| s.actions.len()).sum();
        let passes = snaps.len() as f64 * self.work.reset + steps as f64 * self.work.control_step;
        let obs = self.run(py, passes, |sim| sim.restore(&snaps))?;
        Ok(obs_array(py, &obs))
    }

    /// Releases the worlds; every later call raises `ClosedError`.
    fn close(&mut self) {
        self.inner = None;
    }

    /// Whether `close()` was called, or a call was interrupted.
    #[getter]
    fn closed(&self) -> bool {
        self.inner.is_none()
    }
}
