//! The current value of every variable of an instance, indexed by value reference.

use crate::variable::{BaseType, Start, VarType, Variable};

/// One variable's value.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// Real.
    Real(f64),
    /// Integer or Enumeration.
    Integer(i32),
    /// Boolean.
    Boolean(bool),
    /// String.
    String(String),
}

/// The values of all variables of one instance, in value-reference order.
#[derive(Clone, Debug, PartialEq)]
pub struct Values {
    values: Vec<Value>,
}

impl Values {
    /// Start values (zero, false or empty for calculated variables).
    pub fn start(variables: &[Variable]) -> Self {
        let values = variables
            .iter()
            .map(|v| match (v.start, v.ty.base()) {
                (Some(Start::Real(x)), _) => Value::Real(x),
                (Some(Start::Integer(i)), _) => Value::Integer(i),
                (Some(Start::Boolean(b)), _) => Value::Boolean(b),
                (Some(Start::String(s)), _) => Value::String(s.to_owned()),
                (None, BaseType::Real) => Value::Real(0.0),
                (None, BaseType::Integer) => Value::Integer(match v.ty {
                    VarType::Enumeration(_) => 1,
                    _ => 0,
                }),
                (None, BaseType::Boolean) => Value::Boolean(false),
                (None, BaseType::String) => Value::String(String::new()),
            })
            .collect();
        Values { values }
    }

    /// All values, in value-reference order.
    pub fn as_slice(&self) -> &[Value] {
        &self.values
    }

    pub(crate) fn slot_mut(&mut self, vr: u32) -> &mut Value {
        &mut self.values[vr as usize]
    }

    /// The Real at `vr`. Panics if `vr` is not a Real: a bug in the FMU crate, caught at
    /// the C boundary.
    #[inline]
    pub fn real(&self, vr: u32) -> f64 {
        match self.values[vr as usize] {
            Value::Real(x) => x,
            ref other => panic!("value reference {vr} is not a Real: {other:?}"),
        }
    }

    /// The Integer (or Enumeration) at `vr`.
    pub fn integer(&self, vr: u32) -> i32 {
        match self.values[vr as usize] {
            Value::Integer(i) => i,
            ref other => panic!("value reference {vr} is not an Integer: {other:?}"),
        }
    }

    /// The Boolean at `vr`.
    pub fn boolean(&self, vr: u32) -> bool {
        match self.values[vr as usize] {
            Value::Boolean(b) => b,
            ref other => panic!("value reference {vr} is not a Boolean: {other:?}"),
        }
    }

    /// The String at `vr`.
    pub fn string(&self, vr: u32) -> &str {
        match &self.values[vr as usize] {
            Value::String(s) => s,
            other => panic!("value reference {vr} is not a String: {other:?}"),
        }
    }

    /// Sets the Real at `vr` (an FMU writing its outputs).
    #[inline]
    pub fn set_real(&mut self, vr: u32, x: f64) {
        self.values[vr as usize] = Value::Real(x);
    }

    /// Sets the Boolean at `vr`.
    #[inline]
    pub fn set_boolean(&mut self, vr: u32, b: bool) {
        self.values[vr as usize] = Value::Boolean(b);
    }

    /// Sets the Integer at `vr`.
    pub fn set_integer(&mut self, vr: u32, i: i32) {
        self.values[vr as usize] = Value::Integer(i);
    }
}
