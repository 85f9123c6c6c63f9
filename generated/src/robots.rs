//! The robots of `robots/`, compiled by [`parallel_robot!`](crate::parallel_robot) at build time.

crate::parallel_robot!(pub mod h4 = "../robots/h4.robot");
