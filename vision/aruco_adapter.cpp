// SPDX-License-Identifier: MIT
// ArUco through the OpenCV 4.6 API (see aruco_adapter.h).
#include "vision/aruco_adapter.h"

#include <opencv2/aruco.hpp>

namespace pilelab::vision {
namespace {

const cv::Ptr<cv::aruco::Dictionary>& dictionary() {
    static const cv::Ptr<cv::aruco::Dictionary> d =
        cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
    return d;
}

} // namespace

std::vector<MarkerDetection> detect_aruco_markers(const cv::Mat& gray) {
    cv::Ptr<cv::aruco::DetectorParameters> p = cv::aruco::DetectorParameters::create();
    p->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
    std::vector<std::vector<cv::Point2f>> corners;
    std::vector<int> ids;
    cv::aruco::detectMarkers(gray, dictionary(), corners, ids, p);
    std::vector<MarkerDetection> out;
    for (std::size_t i = 0; i < ids.size(); ++i) {
        MarkerDetection m;
        m.id = ids[i];
        for (std::size_t k = 0; k < 4; ++k) m.corners[k] = corners[i][k];
        out.push_back(m);
    }
    return out;
}

cv::Mat draw_aruco_marker(int id, int side_px) {
    cv::Mat m;
    cv::aruco::drawMarker(dictionary(), id, side_px, m, 1);
    return m;
}

int aruco_dictionary_size() {
    return dictionary()->bytesList.rows;
}

} // namespace pilelab::vision
