//! `SharedWorld`: one Rapier world of up to [`MAX_CELLS`] cells, stepped one control period at
//! a time for all of them.
//!
//! Why share: every contact of a cell involves its one dynamic body, the peg group, so alone each
//! of its manifolds is its own solver colour and fills one lane of a 4-lane bundle. Cells in one
//! world (Rapier solves all awake bodies as one island) fill the other lanes with their own
//! manifolds of the same colour (docs/physics.md, "Several cells in one world"). The cells sit
//! at the same place, apart by their collision groups. With the vendored colouring patch
//! (`pead-canonical-colours`) a body's pairs are coloured by collider index, so a cell's numbers
//! do not depend on the other cells: a cell of a four-cell world is bit for bit the same cell
//! alone, and a reset (`cell.rs`) leaves no history.

use crate::cell::{Cell, Order};
use crate::config::SimConfig;
use crate::contact_filter::ContactFilter;
use crate::env::StepResult;
use crate::error::SimError;
use crate::rapier::prelude::*;
use crate::scene;
use crate::wrist::{OUTSIDE_SOLVER, PER_SUBSTEP, SavedLoad, SubstepSpring};
use pead_controller::ConfigError;

/// The most cells one world holds. A colour's bundle fills its 4 lanes only where 4 cells have a
/// manifold of that colour, and cells in different contact states have different numbers of
/// manifolds: more cells fill more lanes (`throughput --vec-only`, 16 envs on one thread: ×1.46,
/// ×1.66, ×1.85 over one world per env at 4, 8, 16 cells; 32 gave ×1.8–2.1 at 32 envs, the
/// cross-cell broad-phase pairs growing with the square). Collision groups allow 32.
pub const MAX_CELLS: usize = 16;

/// Physics steps run once after building, so the settled state holds a world at rest (gravity
/// sag of the coupling, ~7 µm, already taken up).
pub const SETTLE_STEPS: usize = 100;

/// Up to [`MAX_CELLS`] cells in one Rapier world.
pub struct SharedWorld {
    config: SimConfig,
    world: PhysicsWorld,
    cells: Vec<Cell>,
    /// The cells' filters as they were before this step's record: the hook's view (reused, so a
    /// physics step allocates nothing).
    before: Vec<ContactFilter>,
    /// Loads replaced by the coupling's spring wrench during a step (`wrist-outside-solver`).
    saved: Vec<Option<SavedLoad>>,
    /// The cells' couplings as the substep hook applies them (`wrist-substep`).
    springs: Vec<SubstepSpring>,
}

impl SharedWorld {
    /// Validates the config and builds `cells` (1 to [`MAX_CELLS`]) cells, settled together.
    pub fn new(config: SimConfig, cells: usize) -> Result<Self, SimError> {
        config.validate()?;
        if cells == 0 || cells > MAX_CELLS {
            return Err(ConfigError::OutsideBound {
                field: "cells".into(),
                value: cells as f64,
                range: format!("[1, {MAX_CELLS}] cells per world"),
            }
            .into());
        }
        let mut world = scene::empty_world(&config);
        let hole_frame = scene::aligned_pose(&config.geometry, 0.0);
        let cells = (0..cells)
            .map(|k| {
                // Each cell collides only with itself.
                let g = Group::from_bits_truncate(1 << k);
                let groups = InteractionGroups::new(g, g, InteractionTestMode::And);
                let info = scene::build_into(&mut world, &config, groups);
                Cell::new(&config, &world, info, groups, hole_frame)
            })
            .collect();
        let mut s = Self {
            config,
            world,
            cells,
            before: Vec::with_capacity(MAX_CELLS),
            saved: Vec::with_capacity(MAX_CELLS),
            springs: Vec::with_capacity(MAX_CELLS),
        };
        for _ in 0..SETTLE_STEPS {
            s.physics_step();
        }
        for c in &mut s.cells {
            c.settle(&s.world);
        }
        Ok(s)
    }

    /// Advances the world one physics step (`physics.dt_s`) with every flange's current
    /// kinematic target, through each cell's contact filter.
    pub fn physics_step(&mut self) {
        self.before.clear();
        self.saved.clear();
        self.springs.clear();
        for c in &mut self.cells {
            self.before.push(*c.filter());
            let saved = c.before_physics(&mut self.world);
            if OUTSIDE_SOLVER {
                self.saved.push(saved);
            }
            if PER_SUBSTEP {
                self.springs
                    .push(SubstepSpring::new(&self.world, c.scene(), c.wrist()));
            }
        }
        let hooks = CellHooks {
            filters: &self.before,
            springs: std::sync::Mutex::new(&mut self.springs),
        };
        self.world.step_with_events(&hooks, &());
        for (c, saved) in self.cells.iter().zip(&self.saved) {
            if let Some(saved) = saved {
                c.after_physics(&mut self.world, *saved);
            }
        }
        for (c, s) in self.cells.iter_mut().zip(&self.springs) {
            s.write_impulses(&mut self.world, c.scene());
            c.set_wrist(s.state);
        }
    }

    /// One control period: every cell carries out its order (`orders[k]` for cell k) over the
    /// period's physics steps. Per cell: `None` for a hold, the step's result for an action, the
    /// first observation (as an autoreset step's result) for a reset. A refused order (a
    /// finished episode, a non-finite action) leaves its cell holding and returns its error.
    pub fn control_step(&mut self, orders: &[Order]) -> Vec<Option<Result<StepResult, SimError>>> {
        debug_assert_eq!(orders.len(), self.cells.len());
        let config = &self.config;
        for (c, o) in self.cells.iter_mut().zip(orders) {
            c.begin(config, &mut self.world, o);
        }
        if self.cells.iter().any(Cell::is_moving) {
            let n = self.config.physics.substeps_per_control();
            for i in 1..=n {
                for c in &mut self.cells {
                    c.drive(&self.config, &mut self.world, i, n);
                }
                self.physics_step();
                for c in &mut self.cells {
                    c.observe(&self.config, &self.world, i, n);
                }
            }
        }
        self.cells.iter_mut().map(Cell::finish).collect()
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// Always false: a world holds at least one cell.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// The cells.
    pub fn cells(&self) -> &[Cell] {
        &self.cells
    }

    /// The configuration every cell was built with.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The Rapier world (diagnostics and tests).
    pub fn world(&self) -> &PhysicsWorld {
        &self.world
    }

    /// Mutable access to the Rapier world (physics tests drive it directly).
    pub fn world_mut(&mut self) -> &mut PhysicsWorld {
        &mut self.world
    }
}

/// The hooks of a shared world's step: the filters of every cell (a pair is filtered by the cell
/// whose peg group it touches; a pair never touches two cells) and, with `wrist-substep`, the
/// cells' couplings, applied at every substep (locked once per substep; only the solver's worker
/// 0 runs the hook).
struct CellHooks<'a> {
    /// One filter per cell.
    filters: &'a [ContactFilter],
    /// One coupling per cell (empty unless `wrist-substep`).
    #[cfg_attr(not(feature = "wrist-substep"), allow(dead_code))]
    springs: std::sync::Mutex<&'a mut [SubstepSpring]>,
}

impl PhysicsHooks for CellHooks<'_> {
    fn modify_solver_contacts(&self, ctx: &mut ContactModificationContext) {
        let (b1, b2) = (ctx.rigid_body1, ctx.rigid_body2);
        if let Some(f) = self
            .filters
            .iter()
            .find(|f| Some(f.body) == b1 || Some(f.body) == b2)
        {
            f.modify_solver_contacts(ctx);
        }
    }

    #[cfg(feature = "wrist-substep")]
    fn substep(&self, ctx: &mut crate::rapier::dynamics::SubstepContext) {
        // A poisoned lock means a panic inside the solver, which has already unwound.
        if let Ok(mut springs) = self.springs.lock() {
            for s in springs.iter_mut() {
                s.substep(ctx);
            }
        }
    }
}
