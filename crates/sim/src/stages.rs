//! Stages at run time (`[[stages]]`, docs/PHYSICS.md section 6): the case's
//! parameter changes applied in time order, each to the material the earlier
//! ones left, and the material they have made current. The case itself never
//! changes: `summary.json` records it as it was given and, separately, the
//! stages applied (`history`).

use crate::case::{Case, Stage};
use serde::Serialize;
use talus_solver::material::MaterialParams;
use talus_solver::space::Real;

/// The stages of a run and the material they have made current.
#[derive(Clone, Debug)]
pub struct Stages {
    /// In time order (the case sorts them).
    list: Vec<Stage>,
    base: MaterialParams,
    current: MaterialParams,
    applied: usize,
    /// The basal pore pressure ratio the stages have set, if any.
    pore_pressure_ratio: Option<Real>,
}

/// A stage as applied: when, and the whole material from then on.
#[derive(Clone, Debug, Serialize)]
pub struct AppliedStage {
    pub time: Real,
    pub material: MaterialParams,
    /// The basal pore pressure ratio from then on, where a stage set one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pore_pressure_ratio: Option<Real>,
}

impl Stages {
    /// None applied yet: the current material is the case's.
    pub fn new(case: &Case) -> Self {
        Self {
            list: case.stages.clone(),
            base: case.material.clone(),
            current: case.material.clone(),
            applied: 0,
            pore_pressure_ratio: None,
        }
    }

    /// The first `applied` stages of `case` applied (a resumed run).
    pub fn restored(case: &Case, applied: usize) -> Result<Self, String> {
        if applied > case.stages.len() {
            return Err(format!(
                "the checkpoint has applied {applied} stages where its case has {}",
                case.stages.len()
            ));
        }
        let mut stages = Self::new(case);
        for _ in 0..applied {
            stages.apply_next();
        }
        Ok(stages)
    }

    fn apply_next(&mut self) {
        let stage = &self.list[self.applied];
        self.current = stage.apply(&self.current);
        self.pore_pressure_ratio = stage.pore_pressure_ratio.or(self.pore_pressure_ratio);
        self.applied += 1;
    }

    /// The pore pressure ratio of the basal law the stages have set so far
    /// (None: the case's own, or its map's).
    pub fn pore_pressure_ratio(&self) -> Option<Real> {
        self.pore_pressure_ratio
    }

    /// Applies every stage whose time has come by `time`; true when any was.
    pub fn apply_due(&mut self, time: Real) -> bool {
        let before = self.applied;
        while self.next_time().is_some_and(|t| t <= time) {
            self.apply_next();
        }
        self.applied > before
    }

    /// The time of the next stage, if any (the integrator does not step past it).
    pub fn next_time(&self) -> Option<Real> {
        self.list.get(self.applied).map(|s| s.time)
    }

    /// The material now.
    pub fn current(&self) -> &MaterialParams {
        &self.current
    }

    /// How many stages have been applied.
    pub fn applied(&self) -> usize {
        self.applied
    }

    /// The stages applied so far, each with the material it made.
    pub fn history(&self) -> Vec<AppliedStage> {
        let mut material = self.base.clone();
        let mut pore_pressure_ratio = None;
        self.list[..self.applied]
            .iter()
            .map(|s| {
                material = s.apply(&material);
                pore_pressure_ratio = s.pore_pressure_ratio.or(pore_pressure_ratio);
                AppliedStage {
                    time: s.time,
                    material: material.clone(),
                    pore_pressure_ratio,
                }
            })
            .collect()
    }
}
