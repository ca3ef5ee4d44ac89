//! The rules of the FMI 2.0 variable schema (§2.2.7 of the standard): which combinations of
//! causality, variability and `initial` are legal, what `initial` defaults to, and in which
//! instance state a variable may be set.

use crate::model::{Causality, Initial, Variability, Variable};

/// The legal values of `initial` for one causality/variability combination (the letters of the
/// standard's table: `A` exact only, `B` approx or calculated, `C` any of the three, `D`/`E` no
/// `initial` at all for inputs and the independent variable).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum InitialRule {
    /// Only `exact` (also the default).
    A,
    /// `approx` or `calculated`; default `calculated`.
    B,
    /// `exact`, `approx` or `calculated`; default `calculated`.
    C,
    /// Input: no `initial` attribute.
    D,
    /// Independent: no `initial` attribute.
    E,
}

/// The standard's table of causality × variability; `None` for a combination that is illegal.
#[must_use]
pub(crate) fn initial_rule(causality: Causality, variability: Variability) -> Option<InitialRule> {
    use Causality as C;
    use InitialRule as R;
    use Variability as V;
    match (variability, causality) {
        (V::Constant, C::Output | C::Local) => Some(R::A),
        (V::Constant, _) => None,
        (V::Fixed | V::Tunable, C::Parameter) => Some(R::A),
        (V::Fixed | V::Tunable, C::CalculatedParameter | C::Local) => Some(R::B),
        (V::Fixed | V::Tunable, _) => None,
        (V::Discrete | V::Continuous, C::Input) => Some(R::D),
        (V::Discrete | V::Continuous, C::Output | C::Local) => Some(R::C),
        (V::Continuous, C::Independent) => Some(R::E),
        (V::Discrete | V::Continuous, _) => None,
    }
}

/// `initial` as the standard defines it when the attribute is absent; `None` for inputs and the
/// independent variable, which have no `initial`.
#[must_use]
pub(crate) fn effective_initial(v: &Variable) -> Option<Initial> {
    if v.initial.is_some() {
        return v.initial;
    }
    match initial_rule(v.causality, v.variability)? {
        InitialRule::A => Some(Initial::Exact),
        InitialRule::B | InitialRule::C => Some(Initial::Calculated),
        InitialRule::D | InitialRule::E => None,
    }
}

/// Whether an explicit `initial` is allowed for the combination.
#[must_use]
pub(crate) fn initial_allowed(rule: InitialRule, initial: Initial) -> bool {
    match rule {
        InitialRule::A => initial == Initial::Exact,
        InitialRule::B => initial != Initial::Exact,
        InitialRule::C => true,
        InitialRule::D | InitialRule::E => false,
    }
}

/// The phases of an instance in which `fmi2Set*` is allowed, as far as the variable is concerned
/// (the call-sequence mask of the function is checked separately).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Settable {
    /// Before `fmi2EnterInitializationMode`.
    pub instantiated: bool,
    /// Between enter and exit of Initialization Mode.
    pub initialization: bool,
    /// After initialization: CS step complete, ME event mode.
    pub initialized: bool,
    /// ME continuous-time mode.
    pub continuous_time: bool,
}

/// Where the standard allows `fmi2Set*` on this variable (FMI 2.0 §3.2.3 and §4.2.4).
#[must_use]
pub(crate) fn settable(v: &Variable) -> Settable {
    if v.variability == Variability::Constant || v.causality == Causality::Independent {
        return Settable::default();
    }
    let initial = effective_initial(v);
    let input = v.causality == Causality::Input;
    Settable {
        instantiated: input || matches!(initial, Some(Initial::Exact | Initial::Approx)),
        initialization: input || initial == Some(Initial::Exact),
        initialized: input
            || (v.causality == Causality::Parameter && v.variability == Variability::Tunable),
        continuous_time: input && v.variability == Variability::Continuous,
    }
}
