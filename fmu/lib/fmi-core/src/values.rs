//! The current value of every variable of an instance, indexed by value reference, and
//! typed keys to read and write them.

use std::marker::PhantomData;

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

/// A Rust type a variable is declared with in [`crate::declare_variables!`]: `f64` (Real),
/// `i32` (Integer and Enumeration), `bool` (Boolean), `String` (String, read as `&str`).
pub trait ValueType: 'static {
    /// The FMI type it stands for.
    const BASE: BaseType;
    /// What reading gives.
    type Read<'a>;
    /// The value, if `v` holds this type.
    fn read(v: &Value) -> Option<Self::Read<'_>>;
    /// The stored value.
    fn into_value(self) -> Value;
}

impl ValueType for f64 {
    const BASE: BaseType = BaseType::Real;
    type Read<'a> = f64;
    #[inline]
    fn read(v: &Value) -> Option<f64> {
        match v {
            Value::Real(x) => Some(*x),
            _ => None,
        }
    }
    #[inline]
    fn into_value(self) -> Value {
        Value::Real(self)
    }
}

impl ValueType for i32 {
    const BASE: BaseType = BaseType::Integer;
    type Read<'a> = i32;
    fn read(v: &Value) -> Option<i32> {
        match v {
            Value::Integer(i) => Some(*i),
            _ => None,
        }
    }
    fn into_value(self) -> Value {
        Value::Integer(self)
    }
}

impl ValueType for bool {
    const BASE: BaseType = BaseType::Boolean;
    type Read<'a> = bool;
    fn read(v: &Value) -> Option<bool> {
        match v {
            Value::Boolean(b) => Some(*b),
            _ => None,
        }
    }
    fn into_value(self) -> Value {
        Value::Boolean(self)
    }
}

impl ValueType for String {
    const BASE: BaseType = BaseType::String;
    type Read<'a> = &'a str;
    fn read(v: &Value) -> Option<&str> {
        match v {
            Value::String(s) => Some(s),
            _ => None,
        }
    }
    fn into_value(self) -> Value {
        Value::String(self)
    }
}

/// The value reference of a variable of Rust type `T`, made only by
/// [`crate::declare_variables!`] (which checks at compile time that the table declares
/// the variable with that type) or by [`Key::find`] (which checks it at run time): so a
/// read through a key always finds a `T`.
pub struct Key<T: ValueType> {
    vr: u32,
    ty: PhantomData<fn() -> T>,
}

impl<T: ValueType> Clone for Key<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T: ValueType> Copy for Key<T> {}

impl<T: ValueType> std::fmt::Debug for Key<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Key({})", self.vr)
    }
}

impl<T: ValueType> PartialEq for Key<T> {
    fn eq(&self, other: &Self) -> bool {
        self.vr == other.vr
    }
}

impl<T: ValueType> Key<T> {
    /// The key of the variable at index `vr` of `table`; panics (at compile time in a
    /// const context) unless that variable's type is `T`.
    pub const fn at(table: &[Variable], vr: usize) -> Self {
        assert!(
            table[vr].ty.base() as u8 == T::BASE as u8,
            "a variable is read with the wrong Rust type"
        );
        Key {
            vr: vr as u32,
            ty: PhantomData,
        }
    }

    /// The key of the variable `name` of `table`, if it exists and has type `T` (a const
    /// fn: a group of variables finds its members at compile time).
    pub const fn find(table: &[Variable], name: &str) -> Option<Self> {
        let mut i = 0;
        while i < table.len() {
            if str_eq(table[i].name, name) {
                return if table[i].ty.base() as u8 == T::BASE as u8 {
                    Some(Key {
                        vr: i as u32,
                        ty: PhantomData,
                    })
                } else {
                    None
                };
            }
            i += 1;
        }
        None
    }

    /// [`Key::find`], panicking (a compile-time error in a const) if it fails.
    pub const fn named(table: &[Variable], name: &str) -> Self {
        match Self::find(table, name) {
            Some(k) => k,
            None => panic!("a group's variable is missing from the table or has another type"),
        }
    }

    /// The value reference.
    pub const fn vr(self) -> u32 {
        self.vr
    }
}

const fn str_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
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

    /// The value of the variable `key` names.
    #[inline]
    pub fn get<T: ValueType>(&self, key: Key<T>) -> T::Read<'_> {
        match T::read(&self.values[key.vr as usize]) {
            Some(v) => v,
            // A key is made only for a variable of its type, and a slot keeps its type.
            None => unreachable!("value reference {} holds another type", key.vr),
        }
    }

    /// Sets the variable `key` names (an FMU writing its outputs).
    #[inline]
    pub fn set<T: ValueType>(&mut self, key: Key<T>, value: T) {
        self.values[key.vr as usize] = value.into_value();
    }

    /// The value at `vr` if it has type `T` (the C layer, after checking the type).
    pub(crate) fn read<T: ValueType>(&self, vr: u32) -> Option<T::Read<'_>> {
        T::read(&self.values[vr as usize])
    }
}
