//! Reference cases (`reyes-case/1`, see `../shared/cases/README.md`): how to render one scene
//! so that this renderer and Blender can be compared.
