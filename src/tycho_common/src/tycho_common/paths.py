"""Where a package's share files (config/, launch/) are, from source, devel or install space."""
import os


def package_dir(package, module_file):
    """Directory of `package`: two levels above its library in the source tree (src/<package>/…),
    otherwise wherever ROS finds it (install space)."""
    source = os.path.abspath(os.path.join(os.path.dirname(module_file), '..', '..'))
    if os.path.isfile(os.path.join(source, 'package.xml')):
        return source
    import rospkg
    return rospkg.RosPack().get_path(package)
