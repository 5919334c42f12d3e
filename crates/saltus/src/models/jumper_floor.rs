//! The paper's model as a [`crate::system::Hybrid`]: a person on a floor moving as
//! `u0 = eta cos(Omega tau)`, solved by the 2-D closed form of [`crate::flow`].
