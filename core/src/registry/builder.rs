//! The typed builder every model uses to describe its type, and the registration macros.

use super::{
    AttrFlags, AttributeInfo, Caster, Embed, Getter, Registry, Setter, TraceAccess, TraceInfo, TypeInfo,
};
use crate::attribute::{AttrKind, AttrType, AttrValue};
use crate::object::{Object, ObjectId, ObjectType};
use crate::time::Time;
use crate::trace::{ErasedTrace, TracedCallback, TracedValue};
use std::any::{Any, TypeId as RustTypeId};
use std::marker::PhantomData;

/// Something attributes and trace sources can be declared on: a concrete registered type or an
/// interface (a trait object type registered with
/// [`register_interface!`](crate::register_interface)).
pub trait Facet: 'static {
    /// Registered name.
    const NAME: &'static str;
    /// The `Self` view of an object, if it is or implements `Self`.
    fn view<'a>(o: &'a dyn Object, reg: &Registry) -> Option<&'a Self>;
    /// The mutable `Self` view of an object.
    fn view_mut<'a>(o: &'a mut dyn Object, reg: &Registry) -> Option<&'a mut Self>;
    /// The `Self` view of an object of concrete type `t`, through embedded parents: the path
    /// every typed access of the simulation takes.
    fn view_in<'a>(o: &'a dyn Object, t: &TypeInfo, reg: &Registry) -> Option<&'a Self>;
    /// Mutable form of [`Facet::view_in`].
    fn view_mut_in<'a>(o: &'a mut dyn Object, t: &TypeInfo, reg: &Registry) -> Option<&'a mut Self>;
}

impl<T: ObjectType> Facet for T {
    const NAME: &'static str = T::NAME;
    fn view<'a>(o: &'a dyn Object, _: &Registry) -> Option<&'a T> {
        o.downcast_ref::<T>()
    }
    fn view_mut<'a>(o: &'a mut dyn Object, _: &Registry) -> Option<&'a mut T> {
        o.downcast_mut::<T>()
    }
    fn view_in<'a>(o: &'a dyn Object, t: &TypeInfo, reg: &Registry) -> Option<&'a T> {
        // The object itself (one type comparison), else the embedded parent of that name.
        o.downcast_ref::<T>().or_else(|| reg.project(o, t, T::NAME)?.downcast_ref::<T>())
    }
    fn view_mut_in<'a>(o: &'a mut dyn Object, t: &TypeInfo, reg: &Registry) -> Option<&'a mut T> {
        if o.is::<T>() {
            return o.downcast_mut::<T>();
        }
        reg.project_mut(o, t, T::NAME)?.downcast_mut::<T>()
    }
}

/// How a concrete type reaches an interface it implements.
pub(crate) struct CasterFns<I: ?Sized + 'static> {
    pub(crate) get: Box<dyn Fn(&dyn Object) -> Option<&I> + Send + Sync>,
    pub(crate) get_mut: Box<dyn Fn(&mut dyn Object) -> Option<&mut I> + Send + Sync>,
}

/// Describes a type: parent, group, help, attributes, trace sources, interfaces. Getters and
/// setters are typed against `T`, so a mismatch between a field and its declaration is a compile
/// error.
pub struct TypeBuilder<T: ?Sized> {
    pub(crate) info: TypeInfo,
    _type: PhantomData<fn() -> Box<T>>,
}

impl<T: ?Sized + Facet> TypeBuilder<T> {
    fn with(info: TypeInfo) -> Self {
        TypeBuilder { info, _type: PhantomData }
    }

    /// Registers `T` as an interface (abstract base); used by `register_interface!`.
    #[doc(hidden)]
    pub fn interface() -> Self {
        let mut info = TypeInfo::empty(T::NAME, RustTypeId::of::<T>(), std::any::type_name::<T>());
        info.is_interface = true;
        Self::with(info)
    }

    /// One sentence saying what the type models.
    pub fn help(mut self, help: &'static str) -> Self {
        self.info.help = help;
        self
    }

    /// The group listings sort the type into (ns-3's `SetGroupName`), e.g. `"Mobility"`.
    pub fn group(mut self, group: &'static str) -> Self {
        self.info.group = group;
        self
    }

    /// The parent is an interface `P`: its attributes and trace sources apply to `T` (through
    /// the caster given with [`TypeBuilder::implements`]).
    pub fn parent<P: ?Sized + Facet>(mut self) -> Self {
        self.info.parent = Some(P::NAME);
        self
    }

    /// Applies `declare` to the builder: declarations shared by several types (an attribute
    /// each declares with its own default) written once.
    pub fn declare(self, declare: impl FnOnce(Self) -> Self) -> Self {
        declare(self)
    }

    /// A deprecated name that still resolves to this type (ns-3 `AddDeprecatedName`).
    pub fn alias(mut self, old_name: &'static str) -> Self {
        self.info.aliases.push(old_name);
        self
    }

    /// An attribute that can be read, written, and given at construction.
    pub fn attr<V: AttrType>(
        self,
        name: &'static str,
        help: &'static str,
        kind: AttrKind,
        default: V,
        get: fn(&T) -> V,
        set: fn(&mut T, V),
    ) -> Self {
        let default = default.to_value();
        self.push_attr(
            name,
            help,
            kind,
            Some(default),
            None,
            AttrFlags::ALL,
            Some(getter(get)),
            Some(setter(set)),
        )
    }

    /// An attribute whose value depends on the simulated time (a position that moves): the
    /// getter and setter receive the current time.
    #[allow(clippy::too_many_arguments)]
    pub fn attr_timed<V: AttrType>(
        self,
        name: &'static str,
        help: &'static str,
        kind: AttrKind,
        default: V,
        get: fn(&T, Time) -> V,
        set: fn(&mut T, Time, V),
    ) -> Self {
        let default = default.to_value();
        self.push_attr(
            name,
            help,
            kind,
            Some(default),
            None,
            AttrFlags::ALL,
            Some(timed_getter(get)),
            Some(timed_setter(set)),
        )
    }

    /// A read-only attribute that depends on the simulated time (a velocity).
    pub fn attr_timed_read_only<V: AttrType>(
        self,
        name: &'static str,
        help: &'static str,
        kind: AttrKind,
        get: fn(&T, Time) -> V,
    ) -> Self {
        let flags = AttrFlags { read: true, write: false, construct: false };
        self.push_attr(name, help, kind, None, None, flags, Some(timed_getter(get)), None)
    }

    /// Like [`TypeBuilder::attr`], with the default in its ns-3 string form (needed for kinds
    /// whose typed value is created per object, such as random variables).
    pub fn attr_text<V: AttrType>(
        self,
        name: &'static str,
        help: &'static str,
        kind: AttrKind,
        default: &'static str,
        get: fn(&T) -> V,
        set: fn(&mut T, V),
    ) -> Self {
        self.push_attr(
            name,
            help,
            kind,
            None,
            Some(default),
            AttrFlags::ALL,
            Some(getter(get)),
            Some(setter(set)),
        )
    }

    /// An attribute that can only be given at construction (and read).
    pub fn attr_construct<V: AttrType>(
        self,
        name: &'static str,
        help: &'static str,
        kind: AttrKind,
        default: V,
        get: fn(&T) -> V,
        set: fn(&mut T, V),
    ) -> Self {
        let default = default.to_value();
        let flags = AttrFlags { read: true, write: false, construct: true };
        self.push_attr(name, help, kind, Some(default), None, flags, Some(getter(get)), Some(setter(set)))
    }

    /// A read-only attribute (a derived or internal value exposed for paths and listings).
    pub fn attr_read_only<V: AttrType>(
        self,
        name: &'static str,
        help: &'static str,
        kind: AttrKind,
        get: fn(&T) -> V,
    ) -> Self {
        let flags = AttrFlags { read: true, write: false, construct: false };
        self.push_attr(name, help, kind, None, None, flags, Some(getter(get)), None)
    }

    /// A pointer attribute to an object of (a type derived from) `target`; config paths
    /// traverse it. Setting it from an object factory creates the object first.
    pub fn pointer(
        self,
        name: &'static str,
        help: &'static str,
        target: &'static str,
        get: fn(&T) -> Option<ObjectId>,
        set: fn(&mut T, Option<ObjectId>),
    ) -> Self {
        let kind = AttrKind::Pointer(target);
        let default = Some(AttrValue::Pointer(None));
        self.push_attr(name, help, kind, default, None, AttrFlags::ALL, Some(getter(get)), Some(setter(set)))
    }

    /// A read-only list of objects (ns-3 `ObjectVectorValue`, e.g. `DeviceList`); config paths
    /// traverse it with an index matcher.
    pub fn object_vec(
        self,
        name: &'static str,
        help: &'static str,
        target: &'static str,
        get: fn(&T) -> &[ObjectId],
    ) -> Self {
        let g: Getter =
            Box::new(move |o, reg, _| T::view(o, reg).map(|t| AttrValue::ObjectVec(get(t).to_vec())));
        let flags = AttrFlags { read: true, write: false, construct: false };
        self.push_attr(name, help, AttrKind::ObjectVec(target), None, None, flags, Some(g), None)
    }

    /// A read-only map of objects by key (ns-3 `ObjectMapValue`, e.g. `UeMap` by RNTI): a
    /// config path's index after it is a key, not a position.
    pub fn object_map(
        self,
        name: &'static str,
        help: &'static str,
        target: &'static str,
        get: fn(&T) -> &[(u64, ObjectId)],
    ) -> Self {
        let g: Getter =
            Box::new(move |o, reg, _| T::view(o, reg).map(|t| AttrValue::ObjectMap(get(t).to_vec())));
        let flags = AttrFlags { read: true, write: false, construct: false };
        self.push_attr(name, help, AttrKind::ObjectMap(target), None, None, flags, Some(g), None)
    }

    /// A trace source with argument type `A`.
    pub fn trace<A: 'static>(
        self,
        name: &'static str,
        help: &'static str,
        get: fn(&mut T) -> &mut TracedCallback<A>,
    ) -> Self {
        let access: TraceAccess =
            Box::new(move |o: &mut dyn Object, reg: &Registry| -> Option<&mut dyn ErasedTrace> {
                let t = T::view_mut(o, reg)?;
                Some(get(t) as &mut dyn ErasedTrace)
            });
        self.push_trace(name, help, std::any::type_name::<A>(), RustTypeId::of::<A>(), access)
    }

    /// A traced value: a trace source with arguments `(old, new)`.
    pub fn traced_value<V: Clone + PartialEq + 'static>(
        self,
        name: &'static str,
        help: &'static str,
        get: fn(&mut T) -> &mut TracedValue<V>,
    ) -> Self {
        let access: TraceAccess =
            Box::new(move |o: &mut dyn Object, reg: &Registry| -> Option<&mut dyn ErasedTrace> {
                let t = T::view_mut(o, reg)?;
                Some(get(t).trace() as &mut dyn ErasedTrace)
            });
        self.push_trace(name, help, std::any::type_name::<(V, V)>(), RustTypeId::of::<(V, V)>(), access)
    }

    #[allow(clippy::too_many_arguments)]
    fn push_attr(
        mut self,
        name: &'static str,
        help: &'static str,
        kind: AttrKind,
        default: Option<AttrValue>,
        default_text: Option<&'static str>,
        flags: AttrFlags,
        get: Option<Getter>,
        set: Option<Setter>,
    ) -> Self {
        self.info.attributes.push(AttributeInfo {
            name,
            help,
            kind,
            flags,
            default: default.unwrap_or(AttrValue::Pointer(None)),
            default_text,
            has_default: flags.construct,
            declared_by: T::NAME,
            get,
            set,
        });
        self
    }

    fn push_trace(
        mut self,
        name: &'static str,
        help: &'static str,
        signature: &'static str,
        arg_type: RustTypeId,
        access: TraceAccess,
    ) -> Self {
        self.info.traces.push(TraceInfo { name, help, signature, arg_type, declared_by: T::NAME, access });
        self
    }

    /// The finished description.
    #[doc(hidden)]
    pub fn finish(self) -> TypeInfo {
        self.info
    }
}

impl<T: ObjectType + Default> TypeBuilder<T> {
    /// A concrete type created with `Default`; used by `register_type!`.
    #[doc(hidden)]
    pub fn concrete() -> Self {
        let mut b = Self::abstract_type();
        b.info.constructor = Some(|| Box::new(T::default()));
        b
    }
}

impl<T: ObjectType> TypeBuilder<T> {
    /// A concrete Rust type that cannot be created by name; used by `register_type!(T, abstract)`.
    #[doc(hidden)]
    pub fn abstract_type() -> Self {
        Self::with(TypeInfo::empty(T::NAME, RustTypeId::of::<T>(), std::any::type_name::<T>()))
    }

    /// `T` implements interface `I`: how to view a `T` as an `I`. Needed for every interface
    /// among `T`'s ancestors (the registry checks it).
    pub fn implements<I: ?Sized + Facet>(mut self, get: fn(&T) -> &I, get_mut: fn(&mut T) -> &mut I) -> Self {
        let fns: CasterFns<I> = CasterFns {
            get: Box::new(move |o| o.downcast_ref::<T>().map(get)),
            get_mut: Box::new(move |o| o.downcast_mut::<T>().map(get_mut)),
        };
        self.info.casters.push(Caster {
            interface: I::NAME,
            interface_type: RustTypeId::of::<I>(),
            fns: Box::new(fns) as Box<dyn Any + Send + Sync>,
        });
        self
    }

    /// The parent is the concrete type `P`, embedded in `T` (composition standing in for ns-3
    /// inheritance, e.g. `Drone` embeds `Node`): `P`'s attributes and trace sources apply to `T`.
    pub fn embeds<P: ObjectType>(mut self, get: fn(&T) -> &P, get_mut: fn(&mut T) -> &mut P) -> Self {
        self.info.parent = Some(P::NAME);
        self.info.embed = Some(Embed {
            get: Box::new(move |o| o.downcast_ref::<T>().map(|t| get(t) as &dyn Object)),
            get_mut: Box::new(move |o| o.downcast_mut::<T>().map(|t| get_mut(t) as &mut dyn Object)),
        });
        self
    }
}

fn getter<T: ?Sized + Facet, V: AttrType>(get: fn(&T) -> V) -> Getter {
    Box::new(move |o, reg, _| T::view(o, reg).map(|t| get(t).to_value()))
}

fn timed_getter<T: ?Sized + Facet, V: AttrType>(get: fn(&T, Time) -> V) -> Getter {
    Box::new(move |o, reg, now| T::view(o, reg).map(|t| get(t, now).to_value()))
}

fn timed_setter<T: ?Sized + Facet, V: AttrType>(set: fn(&mut T, Time, V)) -> Setter {
    Box::new(move |o, value, cx| {
        let typed = V::from_value(value, cx).ok_or("value of another type than the field")?;
        let now = cx.now;
        let t = T::view_mut(o, cx.registry).ok_or("object does not have this attribute's type")?;
        set(t, now, typed);
        Ok(())
    })
}

fn setter<T: ?Sized + Facet, V: AttrType>(set: fn(&mut T, V)) -> Setter {
    Box::new(move |o, value, cx| {
        let typed = V::from_value(value, cx).ok_or("value of another type than the field")?;
        let t = T::view_mut(o, cx.registry).ok_or("object does not have this attribute's type")?;
        set(t, typed);
        Ok(())
    })
}

/// Registers a model type (it must implement [`ObjectType`] and, unless `abstract` is given,
/// `Default`). The registry collects it at start-up.
///
/// ```
/// use iodsim_core::{register_type, registry::registry, Object, ObjectType, TypeBuilder};
///
/// #[derive(Default)]
/// struct Marker;
/// impl Object for Marker {}
/// impl ObjectType for Marker {
///     const NAME: &'static str = "example::Marker";
///     fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
///         t.help("Marks a place.")
///     }
/// }
/// register_type!(Marker);
///
/// assert!(registry().get("example::Marker").is_ok());
/// ```
#[macro_export]
macro_rules! register_type {
    ($t:ty) => {
        $crate::inventory::submit! {
            $crate::registry::TypeEntry {
                build: || <$t as $crate::ObjectType>::describe($crate::registry::TypeBuilder::<$t>::concrete()).finish(),
            }
        }
    };
    ($t:ty, abstract) => {
        $crate::inventory::submit! {
            $crate::registry::TypeEntry {
                build: || <$t as $crate::ObjectType>::describe($crate::registry::TypeBuilder::<$t>::abstract_type()).finish(),
            }
        }
    };
}

/// Registers a trait as an interface type (an abstract ns-3 base such as `ns3::MobilityModel`):
/// `register_interface!(dyn MobilityModel, "ns3::MobilityModel", describe_fn)`, where
/// `describe_fn(TypeBuilder<dyn MobilityModel>) -> TypeBuilder<dyn MobilityModel>` declares the
/// attributes and trace sources every implementor has. Implementors declare the cast with
/// [`TypeBuilder::implements`].
#[macro_export]
macro_rules! register_interface {
    ($t:ty, $name:literal, $describe:path) => {
        impl $crate::registry::Facet for $t {
            const NAME: &'static str = $name;
            fn view<'a>(o: &'a dyn $crate::Object, reg: &$crate::registry::Registry) -> Option<&'a Self> {
                reg.cast::<Self>(o)
            }
            fn view_mut<'a>(
                o: &'a mut dyn $crate::Object,
                reg: &$crate::registry::Registry,
            ) -> Option<&'a mut Self> {
                reg.cast_mut::<Self>(o)
            }
            fn view_in<'a>(
                o: &'a dyn $crate::Object,
                t: &$crate::registry::TypeInfo,
                reg: &$crate::registry::Registry,
            ) -> Option<&'a Self> {
                reg.cast_in::<Self>(o, t)
            }
            fn view_mut_in<'a>(
                o: &'a mut dyn $crate::Object,
                t: &$crate::registry::TypeInfo,
                reg: &$crate::registry::Registry,
            ) -> Option<&'a mut Self> {
                reg.cast_mut_in::<Self>(o, t)
            }
        }
        $crate::inventory::submit! {
            $crate::registry::TypeEntry {
                build: || $describe($crate::registry::TypeBuilder::<$t>::interface()).finish(),
            }
        }
    };
}
