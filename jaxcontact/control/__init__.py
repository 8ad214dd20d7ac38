"""Control through the hip: contact editing (the paper's Eq. 6), speed scaling, hip replacement and
projection. Not implemented yet; the manifold's projection is :func:`jaxcontact.manifold.project_clip`."""

__all__: list[str] = []
