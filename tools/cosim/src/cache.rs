//! What the master has read of a component's Real variables since they last changed, so
//! that the connections and the recorder of a communication step share one fmi2GetReal
//! per component (as libcosim's slave simulators keep their outputs between a step and
//! the next exchange).
//!
//! A value stays valid until the component steps, or until an input it depends on is set
//! (the `dependencies` of ModelStructure/Outputs; a variable without declared
//! dependencies, or that is not an output, is taken to depend on every input). When a
//! read meets an invalid value, every invalid value the master reads of that component is
//! fetched again in one call; the values are the ones the FMU returns at that moment, so
//! a run records exactly what it recorded before the cache.

use anyhow::Result;
use std::collections::HashMap;
use twr_import::model_description::{Causality, ModelDescription};
use twr_import::slave::Slave;

/// The place of a list of value references in a [`RealCache`], made once by
/// [`RealCache::plan`] so that a read looks nothing up.
#[derive(Clone, Debug, Default)]
pub struct ReadPlan(Vec<usize>);

/// The entries of a [`RealCache`] that a set of inputs invalidates, made once by
/// [`RealCache::invalidation`].
#[derive(Clone, Debug, Default)]
pub struct Invalidation(Vec<usize>);

/// The Real values of one component read by the master, with what makes each stale.
#[derive(Debug, Default)]
pub struct RealCache {
    /// The value references read, in the order the plans were made.
    vrs: Vec<u32>,
    values: Vec<f64>,
    valid: Vec<bool>,
    /// How many entries are not valid (0: a read only copies).
    stale: usize,
    /// Each entry's inputs (value references), `None` for "every input".
    depends_on: Vec<Option<Vec<u32>>>,
    /// The declared dependencies of the outputs: vr → input vrs.
    outputs: HashMap<u32, Vec<u32>>,
    /// Buffers of the refetch.
    stale_vrs: Vec<u32>,
    stale_values: Vec<f64>,
}

impl RealCache {
    /// An empty cache for a component described by `md`.
    pub fn new(md: &ModelDescription) -> Self {
        let input_vr = |index: usize| {
            md.variables
                .get(index.wrapping_sub(1))
                .filter(|v| v.causality == Causality::Input)
                .map(|v| v.value_reference)
        };
        let outputs = md
            .outputs
            .iter()
            .filter_map(|u| {
                let v = md.variables.get(u.index.wrapping_sub(1))?;
                let inputs = u.dependencies.as_ref()?;
                Some((
                    v.value_reference,
                    inputs.iter().filter_map(|&d| input_vr(d)).collect(),
                ))
            })
            .collect();
        RealCache {
            outputs,
            ..RealCache::default()
        }
    }

    /// Where `vrs` are kept (entries added as needed, invalid until read).
    pub fn plan(&mut self, vrs: &[u32]) -> ReadPlan {
        ReadPlan(vrs.iter().map(|&vr| self.entry(vr)).collect())
    }

    fn entry(&mut self, vr: u32) -> usize {
        if let Some(k) = self.vrs.iter().position(|&v| v == vr) {
            return k;
        }
        self.vrs.push(vr);
        self.values.push(0.0);
        self.valid.push(false);
        self.stale += 1;
        self.depends_on.push(self.outputs.get(&vr).cloned());
        self.vrs.len() - 1
    }

    /// The entries that setting the inputs `inputs` makes stale; made after every plan
    /// (entries planned later are not in it).
    pub fn invalidation(&self, inputs: &[u32]) -> Invalidation {
        let stale = (0..self.vrs.len()).filter(|&k| match &self.depends_on[k] {
            Some(deps) => deps.iter().any(|d| inputs.contains(d)),
            None => true,
        });
        Invalidation(stale.collect())
    }

    /// Reads the values of `plan` into `out`: from the cache, or with one fmi2GetReal of
    /// every stale entry when one of them is stale.
    pub fn read(&mut self, slave: &Slave, plan: &ReadPlan, out: &mut [f64]) -> Result<()> {
        if self.stale > 0 && plan.0.iter().any(|&k| !self.valid[k]) {
            self.refetch(slave)?;
        }
        for (o, &k) in out.iter_mut().zip(&plan.0) {
            *o = self.values[k];
        }
        Ok(())
    }

    fn refetch(&mut self, slave: &Slave) -> Result<()> {
        self.stale_vrs.clear();
        for (k, &vr) in self.vrs.iter().enumerate() {
            if !self.valid[k] {
                self.stale_vrs.push(vr);
            }
        }
        self.stale_values.resize(self.stale_vrs.len(), 0.0);
        slave.get_real(&self.stale_vrs, &mut self.stale_values)?;
        let mut fetched = self.stale_values.iter();
        for (value, valid) in self.values.iter_mut().zip(self.valid.iter_mut()) {
            if !*valid {
                *value = *fetched.next().expect("one value per stale entry");
                *valid = true;
            }
        }
        self.stale = 0;
        Ok(())
    }

    /// Inputs were set: the entries of `invalidation` are stale.
    pub fn inputs_set(&mut self, invalidation: &Invalidation) {
        for &k in &invalidation.0 {
            if std::mem::replace(&mut self.valid[k], false) {
                self.stale += 1;
            }
        }
    }

    /// The component stepped, was initialized or restored: every entry is stale.
    pub fn clear(&mut self) {
        self.valid.fill(false);
        self.stale = self.valid.len();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn invalidated(cache: &RealCache, inputs: &[u32]) -> Vec<usize> {
        cache.invalidation(inputs).0
    }

    /// An output with declared dependencies goes stale only when one of them is set; one
    /// without declarations, or a variable that is not an output, with any input.
    #[test]
    fn declared_dependencies_decide_what_goes_stale() {
        let mut cache = RealCache::default();
        cache.outputs.insert(10, vec![1]);
        cache.outputs.insert(11, vec![]);
        let plan = cache.plan(&[10, 11, 12]);
        assert_eq!(plan.0, vec![0, 1, 2]);
        assert_eq!(invalidated(&cache, &[1]), vec![0, 2]);
        assert_eq!(invalidated(&cache, &[2]), vec![2]);
        // The same vr planned twice shares its entry.
        assert_eq!(cache.plan(&[12, 10]).0, vec![2, 0]);
    }
}
