"""`quad-bag`: quad_tools' bag info and play (quad_tools.bag), whose Foxglove view
(play --foxglove) names quadflight's shipped layout for the app to import.

    quad-bag info BAG
    quad-bag play BAG [--rate R] [--topics T ...] [--wait-s S] [--clock-hz HZ]
                      [--foxglove [PORT]]
"""
import sys

from quad_bringup.view.foxglove_layout import layout_path
from quad_tools import bag

VIEW_NAME = 'quadflight bag'  # the server's name in the Foxglove app


def main(argv=None) -> int:
    return bag.main(argv, layout=layout_path(), view_name=VIEW_NAME)


if __name__ == '__main__':
    sys.exit(main())
