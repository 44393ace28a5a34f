//! The kinds a model file may name.

use super::{motoneuron, nap, Kind, KindRef};

/// The neuron kinds known to the model loader.
#[derive(Clone, Debug)]
pub struct Registry {
    kinds: Vec<KindRef>,
}

impl Registry {
    /// The paper's three types.
    pub fn standard() -> Registry {
        Registry {
            kinds: vec![
                KindRef(&nap::CPG),
                KindRef(&nap::INTERNEURON),
                KindRef(&motoneuron::MOTONEURON),
            ],
        }
    }

    /// This registry and `kind` (which replaces a kind of the same name).
    pub fn with(mut self, kind: &'static dyn Kind) -> Registry {
        self.kinds.retain(|k| k.name() != kind.name());
        self.kinds.push(KindRef(kind));
        self
    }

    pub fn find(&self, name: &str) -> Option<KindRef> {
        self.kinds.iter().copied().find(|k| k.name() == name)
    }

    /// The names, in registration order.
    pub fn names(&self) -> Vec<&'static str> {
        self.kinds.iter().map(|k| k.name()).collect()
    }
}

impl Default for Registry {
    fn default() -> Self {
        Registry::standard()
    }
}
